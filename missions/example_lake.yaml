# An example mission. Validate it with:   companion check missions/example_lake.yaml
# Run it with:                           companion run --mission missions/example_lake.yaml
# Relative paths are relative to this file.

# How the Raspberry Pi reaches the firmware: serial:///dev/ttyUSB0:921600 (the ESP32's USB port),
# or udpin://0.0.0.0:14550, udpout://HOST:PORT, tcp://HOST:PORT.
link: serial:///dev/ttyUSB0:921600

# The local frame's origin (x east, y north, metres): the lower-left corner of the area below,
# e.g. the origin of your prior map. Everything the boat does happens in this frame.
origin: {lat: 46.06660, lon: 11.15020}

# Where to go: {x: .., y: ..} in metres from the origin, or {lat: .., lon: ..}.
target: {x: 38.0, y: 31.0}

# Water deeper than this is unsafe (L_d); shallower than shallow_limit_m is the shore.
depth_limit_m: 3.0
shallow_limit_m: 0.3
goal_radius_m: 1.0

# The area the belief covers (metres east and north of the origin).
area: {width_m: 50, height_m: 50}

# Optional: the boat stops if it leaves this polygon (>= 3 points, metres or lat/lon).
geofence:
  - {x: 2, y: 2}
  - {x: 48, y: 2}
  - {x: 48, y: 48}
  - {x: 2, y: 48}

# The policy (an ONNX file exported by `python -m training export`).
policy: ../models/default.onnx

# The GP belief (metres). Unset fields are what the policy was trained with (the settings
# exported with it); a field set here overrides that -- the policy then sees a belief it
# did not learn on, so change one only on purpose (e.g. sigma_sbes_m for another sounder).
belief:
  cell_size_m: 1.0
  lengthscale_m: 3.0
  sigma_sbes_m: 0.1
  prior_mean_m: 1.5
  prior_var: 1.0

# Seconds. The firmware stops the thrusters on its own after 0.5 s without commands.
timeouts: {heartbeat_s: 3, sample_s: 1, sbes_s: 1, gnss_s: 1, connect_s: 30, mission_s: 600}

# When the serial line drops: reconnect and resume, or stop.
on_link_loss: reconnect

# A boat that has moved less than move_m in stuck_s is shown the target turned angle_deg
# (right, then left) for escape_s, so it stops holding station in front of a shore
# (docs/field.md). These are the defaults; `escape: off` turns it off.
escape: {stuck_s: 30, move_m: 2, escape_s: 20, angle_deg: 45}

# Each run writes a directory here: tlog, samples.csv, summary.json, report.png.
log_dir: ../runs/missions

# Optional: MAVLink2 signing (a file holding a 64-hex-character key). Give the firmware the same key once:
#   companion signing --link serial:///dev/ttyUSB0:921600 --key boat.key   (it keeps it across reboots)
# signing_key: boat.key

# Optional: forward the boat's messages to a ground station (QGroundControl, MAVProxy).
gcs_forward: udpout://127.0.0.1:14550
