# Configuration of the live HRV node (`sh_cardio hrv`), the values it uses without --config.
# Every key may be left out (the value shown is then used). ROS parameters (-p, --params-file,
# `ros2 param set /hrv ...`) override the hrv: section; see docs/HRV.md, "Live node".

hrv:
  window_s: 300.0            # sliding window, source time [s] (10 ..= 3600; 300 Task Force, 60 ultra-short)
  update_period_s: 5.0       # an hrv message every this much source time [s] (0.5 ..= 3600)
  method: neurokit2          # neurokit2 (NeuroKit2 0.3.0 defaults) | task_force
  artefact_correction: false # Lipponen & Tarvainen (2019) correction before analysis

node:
  name: hrv                  # node name
  namespace: /               # namespace; `heartbeat` and `hrv` are relative: it selects the patient
  service_mapping: fastdds   # fastdds (ROS 2 default RMW) | cyclonedds (rmw_cyclonedds peers)
  network: localhost         # localhost (default: traffic stays on this machine) | subnet
  domain_id: ~               # DDS domain; ~ = ROS_DOMAIN_ID or 0
  rosout: true               # also log to /rosout
  heartbeat_depth: 10000     # keep-last depth of the reliable heartbeat subscription (1 ..= 100000)
  remap: {}                  # topic/service remapping, e.g. {heartbeat: /patient_a/heartbeat}
