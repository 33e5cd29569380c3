# Example rig calibration in the irispath YAML format (calib/README.md).
#
# The values are those of the synthetic Copernicus rig (synth/src/rig.rs) at the reference
# image sizes, not a measured calibration. Frames: base_link x forward, y left, z up; camera
# optical frames z forward, x right, y down. Each transform is the pose of `child` in
# `parent` (x_parent = R x_child + t), translation in metres, rotation either as a unit
# quaternion [x, y, z, w] or as rpy_deg [roll, pitch, yaw] in degrees (R = Rz(yaw) Ry(pitch)
# Rx(roll), as in ROS). A positive pitch tilts a sensor's x axis down.
version: 1
rig: copernicus-synthetic
transforms:
  - parent: base_link
    child: imu_link
    translation: [0.05, 0.0, 0.12]
    rotation: [0.0, 0.0, 0.0, 1.0]
  - parent: base_link
    child: gnss_link
    translation: [-0.2, 0.0, 1.2]
    rotation: [0.0, 0.0, 0.0, 1.0]
  - parent: base_link
    child: velodyne
    translation: [0.0, 0.0, 1.1]
    rotation: [0.0, 0.0, 0.0, 1.0]
  - parent: base_link
    child: livox_mid360
    translation: [0.32, 0.0, 0.52]
    rpy_deg: [0.0, 30.0, 0.0]
  - parent: base_link
    child: livox_hap
    translation: [0.58, 0.0, 0.3]
    rpy_deg: [0.0, 6.0, 0.0]
  # Each camera: a body-aligned mount pitched down, then the fixed optical rotation.
  - parent: base_link
    child: ir_camera_link
    translation: [0.45, -0.18, 0.7]
    rpy_deg: [0.0, 12.0, 0.0]
  - parent: ir_camera_link
    child: ir_camera_optical
    translation: [0.0, 0.0, 0.0]
    rpy_deg: [-90.0, 0.0, -90.0]
  - parent: base_link
    child: rgb_camera_link
    translation: [0.52, 0.18, 0.57]
    rpy_deg: [0.0, 28.0, 0.0]
  - parent: rgb_camera_link
    child: rgb_camera_optical
    translation: [0.0, 0.0, 0.0]
    # The same optical rotation as a quaternion (x y z w).
    rotation: [-0.5, 0.5, -0.5, 0.5]
cameras:
  # FLIR Hadron (LWIR), 640x512.
  ir_camera_optical:
    width: 640
    height: 512
    model: plumb_bob
    K: [686.3, 0.0, 321.3, 0.0, 686.3, 253.4, 0.0, 0.0, 1.0]
    D: [-0.12, 0.09, -0.0008, 0.0005, -0.02]
  # FLIR BlackFly S (RGB), 2048x1536.
  rgb_camera_optical:
    width: 2048
    height: 1536
    model: plumb_bob
    K: [1462.4, 0.0, 1031.2, 0.0, 1462.4, 761.9, 0.0, 0.0, 1.0]
    D: [-0.085, 0.062, 0.0006, -0.0004, -0.011]
