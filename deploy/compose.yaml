# A whole team on one box: router, monitor, three robots of missions/smoke.toml, world; each
# its own container (image: deploy/Dockerfile), all clients of the router service.
#
#   docker compose -f deploy/compose.yaml up --build        # MUSTER_SPEED=5 for 5x real time
#   MUSTER_MISSION=$PWD/missions/warehouse.toml ...         # another mission: one service per robot
#
# The run's event log lands in deploy/runs/compose (muster report deploy/runs/compose --check).
# Each command stays on one line, a JSON list: tests/integration/test_deploy_recipes.py runs
# exactly these commands against a router on 127.0.0.1 (no docker needed).
x-muster: &muster
  image: muster:latest
  init: true  # a PID 1 that forwards SIGTERM: every muster process exits 0 on it
  volumes:
    - ${MUSTER_MISSION:-../missions/smoke.toml}:/etc/muster/mission.toml:ro
    - ./runs:/var/lib/muster

services:
  router:
    <<: *muster
    build: { context: .., dockerfile: deploy/Dockerfile }
    command: ["muster", "router", "--listen", "tcp/0.0.0.0:7447"]
  monitor:
    <<: *muster
    depends_on: [router]
    command: ["muster", "monitor", "--mission", "/etc/muster/mission.toml", "--connect", "tcp/router:7447", "--run-dir", "/var/lib/muster/compose"]
  r1:
    <<: *muster
    depends_on: [router]
    command: ["muster", "agent", "--id", "r1", "--mission", "/etc/muster/mission.toml", "--connect", "tcp/router:7447"]
  r2:
    <<: *muster
    depends_on: [router]
    command: ["muster", "agent", "--id", "r2", "--mission", "/etc/muster/mission.toml", "--connect", "tcp/router:7447"]
  r3:
    <<: *muster
    depends_on: [router]
    command: ["muster", "agent", "--id", "r3", "--mission", "/etc/muster/mission.toml", "--connect", "tcp/router:7447"]
  world:
    <<: *muster
    # After the robots and the monitor: the cores start at the world's first state.
    depends_on: [monitor, r1, r2, r3]
    command: ["muster", "world", "/etc/muster/mission.toml", "--connect", "tcp/router:7447", "--speed", "${MUSTER_SPEED:-1}"]
