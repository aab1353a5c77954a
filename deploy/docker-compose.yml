# The Flotilla fleet in containers: a Zenoh router, the world, the gateway
# and the eight agents of BRIEF.md, each its own service. Every container
# is a Zenoh client of the router (explicit endpoint, no multicast); the
# host reaches the fleet on the router's published port 7447.
#
#   deploy/up.sh                                   build and start, wait for quorum
#   flotilla mission "Go to the kitchen" --connect tcp/127.0.0.1:7447 --fleet docker
#   deploy/down.sh                                 stop and remove (the store volume stays)
#
# Restart policies, chosen on purpose (ISO 3691-4 thinking):
# - agents: unless-stopped. A restarted agent is a new incarnation that
#   starts idle: it holds no task until the fleet commits one to it, and
#   the world's command watchdog has stopped its robot meanwhile. It never
#   resumes a motion by itself.
# - the router and the gateway: unless-stopped (the gateway's missions are
#   in its volume; it catches up with the fleet on start).
# - sim-world: no. It stands for the physical world; restarting it would
#   teleport every robot home. If it dies, the agents stop (stale world).
#
# Every `image:` is paired with `build:` so nothing is pulled. BASE is the
# base image (deploy/base-image.sh builds one where nothing can be pulled).
version: "2.4"

x-image: &image
  image: flotilla/fleet:local
  build:
    context: ./context
    args:
      BASE: ${FLOTILLA_BASE:-debian:bookworm-slim}
  init: true
  environment:
    RUST_LOG: ${RUST_LOG:-info,zenoh=warn}

services:
  router:
    <<: *image
    command: ["flotilla", "router", "--listen", "tcp/0.0.0.0:7447", "--lease-ms", "1000"]
    ports: ["127.0.0.1:${FLOTILLA_PORT:-7447}:7447"]
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/7447"]
      interval: 2s
      timeout: 2s
      retries: 15

  sim-world:
    <<: *image
    command: ["sim-world", "--scenario", "/opt/flotilla/scenarios/${FLOTILLA_SCENARIO:-warehouse}.json",
              "--fleet", "${FLOTILLA_FLEET:-docker}", "--mode", "client", "--connect", "tcp/router:7447",
              "--lease-ms", "1000"]
    restart: "no"
    depends_on:
      router: {condition: service_healthy}
    healthcheck: &reach-router
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/router/7447"]
      interval: 2s
      timeout: 2s
      retries: 15

  gateway:
    <<: *image
    command: ["fleet-coordinator", "--fleet", "${FLOTILLA_FLEET:-docker}", "--mode", "client",
              "--connect", "tcp/router:7447", "--lease-ms", "1000", "--data-dir", "/var/lib/flotilla/gateway"]
    volumes: ["gateway-store:/var/lib/flotilla"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
    healthcheck: *reach-router

  leader-1:
    <<: *image
    command: ["agent", "--id", "leader-1", "--role", "leader", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

  coordinator-1:
    <<: *image
    command: ["agent", "--id", "coordinator-1", "--role", "coordinator", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

  worker-1:
    <<: *image
    command: ["agent", "--id", "worker-1", "--role", "worker", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

  worker-2:
    <<: *image
    command: ["agent", "--id", "worker-2", "--role", "worker", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

  worker-3:
    <<: *image
    command: ["agent", "--id", "worker-3", "--role", "worker", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

  worker-4:
    <<: *image
    command: ["agent", "--id", "worker-4", "--role", "worker", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

  scout-1:
    <<: *image
    command: ["agent", "--id", "scout-1", "--role", "scout", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

  specialist-1:
    <<: *image
    command: ["agent", "--id", "specialist-1", "--role", "specialist", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router:7447", "--lease-ms", "1000"]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
      sim-world: {condition: service_started}
    healthcheck: *reach-router

volumes:
  gateway-store:
