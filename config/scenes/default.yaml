# Default closed-loop scene. Frame: the PSM base (PSM1_base), where the simulated PSM's tool
# tip starts at (0, 0, -0.1135) m. Paths are relative to the repository root.
# pose: xyz [m], rpy [rad] (roll about x, then pitch about y, then yaw about z; fixed axes).
meshes:
  - id: organ
    file: scene_meshes/organ_dome.ply
    xyz: [0.0, 0.0, -0.152]   # dome top at z = -0.132 m: the SPR (r = 15 mm) touches 3.5 mm below the start
    rpy: [0.0, 0.0, 0.0]
  - id: rib
    file: scene_meshes/rib_bar.stl
    xyz: [0.0, 0.022, -0.1325]  # lies across the organ, partly sunk into it
    rpy: [0.0, 0.0, 0.0]
