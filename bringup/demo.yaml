# demo-watch: /relay/MTMR/measured_js
# The foundation demo graph: a simulated arm's joint states (Fast DDS) relayed by a second
# process on the other vendor (Cyclone DDS), watched by the CLI. Until the closed haptic
# loop exists, this is what bringup/demo runs.
domain: 21
qos_file: config/qos.yaml
processes:
  - name: arm
    backend: fastdds
    restart: on-failure
    components:
      - type: palpate::JointStateSource
        name: mtm_source
        parameters: {rate_hz: 1000, joints: 7}
  - name: relay
    backend: cyclonedds
    restart: on-failure
    components:
      - type: palpate::JointStateRelay
        name: relay
