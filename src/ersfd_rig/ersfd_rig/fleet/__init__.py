"""ROS-free fleets: FLEET.yaml's schema, the rigs' operating profiles, wear laws, oil viscosity
against temperature, the ground-truth event log, and the scenario that turns a fleet into
per-rig timelines (the `fleet` command runs them on the ROS side)."""
