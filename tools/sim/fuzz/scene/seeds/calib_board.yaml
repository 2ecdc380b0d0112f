# The laser-to-camera calibration of Lin, Chang, Dopfer and Wang (JISE 2012), section 2.3 (after
# Li and Liu), as a capture for `strata sim`: the robot of section 4.1 (SICK S200 at 20 cm,
# Bumblebee 23 cm above it; the sensors of scenes/paper_room.yaml) stands still at the origin
# while a white triangular board, apex up, its base 10 cm above the floor, is placed in front of
# it at 20 random poses. The laser plane crosses the board's slanted sides AB and AC 10 cm above
# the base; the images shows the whole triangle against a dark far wall and, above it, the
# renderer's dark background (grey 40). Beams past the board read the wall (6 m), those past the
# wall max range, so the board's segment stands out by its range. The board's true poses, corners
# and laser crossings go to board.yaml. Format: docs/formats.md, 'Scene file' and 'Capture folder'.
scene: calib-board
seed: 15
boxes:
  # A dark, faintly textured wall 6 m ahead, wider than the camera's view.
  - {name: far_wall, min: [6.0, -8.0, 0.0], max: [6.1, 8.0, 3.0],
     texture: {kind: noise, scale: 0.1, contrast: 0.08, shade: 45}}
robot:
  radius: 0.2
  height: 0.5
  laser: {height: 0.20, fov_deg: 270, step_deg: 0.5, max_range: 50.0, range_sigma: 0.01, rate_hz: 10}
  camera: {above_laser: 0.23, baseline: 0.12, hfov_deg: 60, width: 640, height: 480, rate_hz: 4, pitch_deg: 0, noise_sigma: 1.0}
calibration:
  # 1.2 m wide, 0.35 m tall: sides 30 deg from the horizontal. The laser finds each side's
  # crossing only to within one beam spacing along the scan line (horizontal); the flatter the
  # side, the less of that error lies across it in the image and the better the crossing's height
  # is known (docs/calibration.md: against the 0.8 x 0.8 m board, the 20-pose error halves).
  board: {apex: up, base: 1.2, height: 0.35, elevation: 0.1, texture: {kind: plain, shade: 230}}
  # Poses that put a corner out of the left image or the laser plane off a side are redrawn.
  # Several distances fix the camera's forward offset; turns and tilts, its angles.
  poses: {count: 20, distance: [1.0, 3.0], lateral: [-1.0, 1.0], yaw_deg: [-35, 35], tilt_deg: [-25, 25]}
  interval: 1.0
  scans_per_pose: 1
