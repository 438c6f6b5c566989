# Operator scenario of the closed-loop demo (sim::OperatorHand): the hand starts at the handle's
# rest position for q_start = [0, 0, 0.2, 0, 0, 0, 0], p = (0, -0.3273, -0.0594) m in MTMR_base.
# With teleop scale 0.2 and R_SM = I the tool tip moves a fifth of this in PSM1_base, from
# (0, 0, -0.1135) m; the organ's top (config/scenes/default.yaml) is touched 17.5 mm of hand
# travel down. Probes: centre (1-4 s), x = +20 mm (6.5-9 s), x = -20 mm (10.5-12 s), then a
# slide across the organ to x = +20 mm (12-16 s) and towards the rib (16-18 s); back up by 20 s.
stiffness: 200
damping: 5
mass: 0.3
wrist_stiffness: 0.5
wrist_damping: 0.02
path:
  - {t: 0, p: [0.0000, -0.3273, -0.0594]}
  - {t: 1, p: [0.0000, -0.3273, -0.0594]}
  - {t: 3, p: [0.0000, -0.3273, -0.1044]}
  - {t: 4, p: [0.0000, -0.3273, -0.1044]}
  - {t: 5, p: [0.0000, -0.3273, -0.0644]}
  - {t: 6.5, p: [0.1000, -0.3273, -0.0644]}
  - {t: 8, p: [0.1000, -0.3273, -0.1044]}
  - {t: 9, p: [0.1000, -0.3273, -0.0644]}
  - {t: 10.5, p: [-0.1000, -0.3273, -0.0644]}
  - {t: 12, p: [-0.1000, -0.3273, -0.1044]}
  - {t: 16, p: [0.1000, -0.3273, -0.1044]}
  - {t: 18, p: [0.0000, -0.2673, -0.0994]}
  - {t: 20, p: [0.0000, -0.3273, -0.0594]}
  - {t: 22, p: [0.0000, -0.3273, -0.0594]}
