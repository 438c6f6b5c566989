# A flat virtual wall 14 mm below the PSM tool tip's start (frame PSM1_base).
meshes:
  - id: wall
    file: scene_meshes/wall_plate.obj
    xyz: [0.0, 0.0, -0.1425]
    rpy: [0.0, 0.0, 0.0]
