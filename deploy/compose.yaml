# SPDX-License-Identifier: Apache-2.0
# The demo in containers: the planning service, the simulated world, the
# perception node and the bridge, one episode on the bundled cabinet (seed 7).
#   docker compose -f deploy/compose.yaml up --build --abort-on-container-exit
# The bridge exits when the episode ends; its report (episode.json, belief.png,
# path.png) is in the `reports` volume. DDS stays on loopback: the three robot
# side processes share one network namespace (the simworld's) and use
# deploy/cyclonedds/loopback.xml as in the tests; only gRPC crosses the
# compose network, from the bridge to the server. docs/deployment.md.
name: gkplan

services:
  server:
    image: gkplan:latest
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    command: ["--listen", "0.0.0.0:50051", "--health-listen", "0.0.0.0:50052",
              "--shutdown-delay-ms", "2000"]
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:50052:50052"
    read_only: true
    stop_grace_period: 30s

  simworld:
    image: gkplan:latest
    entrypoint: ["/opt/gkplan/bin/gkplan-simworld"]
    command: ["--scenario", "cabinet", "--seed", "7", "--domain", "7",
              "--dds-config", "/opt/gkplan/deploy/cyclonedds/loopback.xml"]

  perception:
    image: gkplan:latest
    network_mode: "service:simworld"
    depends_on: [simworld]
    entrypoint: ["/opt/gkplan/bin/gkplan-perception"]
    # The cabinet's grasp point [m] and goal [m], and its tags [m], as
    # `gkplan episode --scenario cabinet` passes them (world.json).
    command: ["node", "--grasp", "0.06,-0.175,0.65", "--displacement", "0.3",
              "--tag-size", "0.05129663675981808", "--domain", "7",
              "--dds-config", "/opt/gkplan/deploy/cyclonedds/loopback.xml"]

  bridge:
    image: gkplan:latest
    network_mode: "service:simworld"
    depends_on: [simworld, perception, server]
    entrypoint: ["/opt/gkplan/bin/gkplan-bridge"]
    command: ["--server", "server:50051", "--robot", "cabinet", "--domain", "7",
              "--dds-config", "/opt/gkplan/deploy/cyclonedds/loopback.xml",
              "--robot-urdf", "/opt/gkplan/deploy/robots/pr2_arm.urdf",
              "--deadline", "10", "--retries", "10", "--report", "/var/lib/gkplan/cabinet"]
    volumes:
      # The image makes /var/lib/gkplan the gkplan user's, and a new volume
      # takes that over.
      - reports:/var/lib/gkplan

volumes:
  reports:
