# Operator scenario (sim::OperatorHand) of the virtual-wall experiment: the hand pulls the handle
# from its start (q_start = [0, 0, 0.2, 0, 0, 0, 0]) to 3 cm past the wall at y = -0.385 m.
# Written by palpate_virtual_wall (experiments::write_scenario).
stiffness: 200
damping: 5
mass: 0.29999999999999999
wrist_stiffness: 0.5
wrist_damping: 0.02
path:
  - {t: 0, p: [5.7450466178720608e-13, -0.32731466640676443, -0.059387002302309144]}
  - {t: 0.29999999999999999, p: [5.7450466178720608e-13, -0.32731466640676443, -0.059387002302309144]}
  - {t: 1, p: [5.7450466178720608e-13, -0.41500000000000004, -0.059387002302309144]}
