# Reference calibration of the Copernicus rig, bundled in the irispath binary
# (`[calibration] source = "reference"`, `irispath calib show`). Format: calib/README.md;
# schema: schemas/calibration.schema.json.
#
# NOT A MEASURED CALIBRATION. The values of every sensor the synthetic rig has (IMU, GNSS
# antenna, Velodyne VLP-32C, Livox Mid360 and HAP, FLIR BlackFly S RGB, FLIR Hadron 640
# thermal) are those of synth/src/rig.rs at the full image sizes, so synthetic runs match it
# exactly. The ZED-2 (not in the synthetic rig) has plausible datasheet values: 1280x720
# rectified images (no distortion), 120 mm baseline, mounted on top of the mast; its
# intrinsics are typical factory values, not those of a particular unit. Replace the whole
# file by a measured calibration before publishing data that depends on it.
#
# Frames: base_link x forward, y left, z up (origin 0.3 m above the ground); camera optical
# frames z forward, x right, y down. Each transform is the pose of `child` in `parent`
# (x_parent = R x_child + t), translation in metres, rotation as rpy_deg [roll, pitch, yaw]
# (R = Rz(yaw) Ry(pitch) Rx(roll), as in ROS; a positive pitch tilts x down) or as a unit
# quaternion [x, y, z, w]. Every transform says where it comes from: `method`, `date`, and
# the one-sigma uncertainty per axis of the parent frame (translation m, rotation deg).
version: 1
rig: copernicus-reference
transforms:
  - parent: base_link
    child: imu_link
    translation: [0.05, 0.0, 0.12]
    rpy_deg: [0.0, 0.0, 0.0]
    provenance:
      method: cad (synthetic rig nominal, synth/src/rig.rs)
      date: "2024-03-01"
      sigma_translation_m: [0.005, 0.005, 0.005]
      sigma_rotation_deg: [0.2, 0.2, 0.3]
  - parent: base_link
    child: gnss_link
    translation: [-0.2, 0.0, 1.2]
    rpy_deg: [0.0, 0.0, 0.0]
    provenance:
      method: tape measure of the antenna lever arm (synthetic rig nominal)
      date: "2024-03-01"
      sigma_translation_m: [0.02, 0.02, 0.02]
      sigma_rotation_deg: [0.0, 0.0, 0.0]
  - parent: base_link
    child: velodyne
    translation: [0.0, 0.0, 1.1]
    rpy_deg: [0.0, 0.0, 0.0]
    provenance:
      method: cad (synthetic rig nominal, synth/src/rig.rs)
      date: "2024-03-01"
      sigma_translation_m: [0.01, 0.01, 0.01]
      sigma_rotation_deg: [0.3, 0.3, 0.5]
  - parent: base_link
    child: livox_mid360
    translation: [0.32, 0.0, 0.52]
    rpy_deg: [0.0, 30.0, 0.0]
    provenance:
      method: cad (synthetic rig nominal, synth/src/rig.rs)
      date: "2024-03-01"
      sigma_translation_m: [0.01, 0.01, 0.01]
      sigma_rotation_deg: [0.5, 0.5, 0.5]
  - parent: base_link
    child: livox_hap
    translation: [0.58, 0.0, 0.3]
    rpy_deg: [0.0, 6.0, 0.0]
    provenance:
      method: cad (synthetic rig nominal, synth/src/rig.rs)
      date: "2024-03-01"
      sigma_translation_m: [0.01, 0.01, 0.01]
      sigma_rotation_deg: [0.5, 0.5, 0.5]
  # Each camera: a body-aligned mount pitched down, then the fixed optical rotation.
  - parent: base_link
    child: rgb_camera_link
    translation: [0.52, 0.18, 0.57]
    rpy_deg: [0.0, 28.0, 0.0]
    provenance:
      method: cad (synthetic rig nominal; the paper's RGB-IR offset and pitch)
      date: "2024-03-01"
      sigma_translation_m: [0.017, 0.017, 0.017]
      sigma_rotation_deg: [0.83, 0.83, 0.83]
  - parent: rgb_camera_link
    child: rgb_camera_optical
    translation: [0.0, 0.0, 0.0]
    rpy_deg: [-90.0, 0.0, -90.0]
    provenance:
      method: optical frame convention (REP 103)
      date: "2024-03-01"
      sigma_translation_m: [0.0, 0.0, 0.0]
      sigma_rotation_deg: [0.0, 0.0, 0.0]
  - parent: base_link
    child: ir_camera_link
    translation: [0.45, -0.18, 0.7]
    rpy_deg: [0.0, 12.0, 0.0]
    provenance:
      method: cad (synthetic rig nominal, synth/src/rig.rs)
      date: "2024-03-01"
      sigma_translation_m: [0.017, 0.017, 0.017]
      sigma_rotation_deg: [0.83, 0.83, 0.83]
  - parent: ir_camera_link
    child: ir_camera_optical
    translation: [0.0, 0.0, 0.0]
    rpy_deg: [-90.0, 0.0, -90.0]
    provenance:
      method: optical frame convention (REP 103)
      date: "2024-03-01"
      sigma_translation_m: [0.0, 0.0, 0.0]
      sigma_rotation_deg: [0.0, 0.0, 0.0]
  - parent: base_link
    child: zed_camera_link
    translation: [0.4, 0.0, 0.95]
    rpy_deg: [0.0, 5.0, 0.0]
    provenance:
      method: datasheet mount (plausible value; ZED-2 not in the synthetic rig)
      date: "2024-03-01"
      sigma_translation_m: [0.02, 0.02, 0.02]
      sigma_rotation_deg: [1.0, 1.0, 1.0]
  - parent: zed_camera_link
    child: zed_left_camera_optical
    translation: [0.0, 0.06, 0.0]
    rpy_deg: [-90.0, 0.0, -90.0]
    provenance:
      method: datasheet (Stereolabs ZED 2, 120 mm baseline; optical convention)
      date: "2024-03-01"
      sigma_translation_m: [0.0005, 0.0005, 0.0005]
      sigma_rotation_deg: [0.05, 0.05, 0.05]
  - parent: zed_camera_link
    child: zed_right_camera_optical
    translation: [0.0, -0.06, 0.0]
    rpy_deg: [-90.0, 0.0, -90.0]
    provenance:
      method: datasheet (Stereolabs ZED 2, 120 mm baseline; optical convention)
      date: "2024-03-01"
      sigma_translation_m: [0.0005, 0.0005, 0.0005]
      sigma_rotation_deg: [0.05, 0.05, 0.05]
cameras:
  # FLIR BlackFly S (RGB), 2048x1536.
  rgb_camera_optical:
    width: 2048
    height: 1536
    model: plumb_bob
    K: [1462.4, 0.0, 1031.2, 0.0, 1462.4, 761.9, 0.0, 0.0, 1.0]
    D: [-0.085, 0.062, 0.0006, -0.0004, -0.011]
  # FLIR Hadron 640 (LWIR), 640x512.
  ir_camera_optical:
    width: 640
    height: 512
    model: plumb_bob
    K: [686.3, 0.0, 321.3, 0.0, 686.3, 253.4, 0.0, 0.0, 1.0]
    D: [-0.12, 0.09, -0.0008, 0.0005, -0.02]
  # Stereolabs ZED 2, HD720 rectified (datasheet-plausible values).
  zed_left_camera_optical:
    width: 1280
    height: 720
    model: none
    K: [528.4, 0.0, 641.2, 0.0, 528.4, 360.8, 0.0, 0.0, 1.0]
  zed_right_camera_optical:
    width: 1280
    height: 720
    model: none
    K: [528.4, 0.0, 638.7, 0.0, 528.4, 359.9, 0.0, 0.0, 1.0]
