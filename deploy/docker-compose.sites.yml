# Two sites joined only through two linked routers: an override of
# docker-compose.yml that stands for a fleet spread over two hosts
# (docs/deploy.md "Beyond one machine").
#
#   FLOTILLA_SITES=2 deploy/up.sh        (deploy/down.sh with the same variable)
#
# - site-a (network site-a): the router the host reaches, sim-world, the
#   gateway, leader-1, coordinator-1, worker-1 and worker-2;
# - site-b (network site-b): router-b, worker-3, worker-4, scout-1 and
#   specialist-1, every one a client of router-b alone;
# - link (network link): router and router-b only. router-b links to
#   router as the `router` identity (deploy/secrets.sh wrote its
#   password); each router enforces the fleet's access-control policy on
#   its own clients.
#
# No container of one site can reach a container of the other (Docker
# isolates bridge networks from each other): every message between the
# sites crosses the link between the routers.
version: "2.4"

networks:
  site-a:
  site-b:
  link:

x-site-b: &site-b
  networks: [site-b]
  depends_on:
    router-b: {condition: service_healthy}
  healthcheck:
    test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/router-b/7447"]
    interval: 2s
    timeout: 2s
    retries: 15

services:
  router:
    networks: [site-a, link]

  router-b:
    image: flotilla/fleet:local
    build:
      context: ./context
      args:
        BASE: ${FLOTILLA_BASE:-debian:bookworm-slim}
    init: true
    command: ["flotilla", "router", "--listen", "tcp/0.0.0.0:7447", "--lease-ms", "1000",
              "--connect", "tcp/router:7447",
              "--zenoh-user", "router", "--zenoh-password-file", "/run/secrets/zenoh-password",
              "--credentials", "/run/secrets/credentials", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--fleet-file", "/opt/flotilla/fleet.json"]
    environment:
      RUST_LOG: ${RUST_LOG:-info,zenoh=warn}
    volumes: ["./secrets/credentials:/run/secrets/credentials:ro",
              "./secrets/router.password:/run/secrets/zenoh-password:ro"]
    networks: [site-b, link]
    restart: unless-stopped
    depends_on:
      router: {condition: service_healthy}
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/7447"]
      interval: 2s
      timeout: 2s
      retries: 15

  sim-world: {networks: [site-a]}
  gateway: {networks: [site-a]}
  leader-1: {networks: [site-a]}
  coordinator-1: {networks: [site-a]}
  worker-1: {networks: [site-a]}
  worker-2: {networks: [site-a]}

  worker-3:
    <<: *site-b
    command: ["agent", "--id", "worker-3", "--role", "worker", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router-b:7447", "--lease-ms", "1000"]
  worker-4:
    <<: *site-b
    command: ["agent", "--id", "worker-4", "--role", "worker", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router-b:7447", "--lease-ms", "1000"]
  scout-1:
    <<: *site-b
    command: ["agent", "--id", "scout-1", "--role", "scout", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router-b:7447", "--lease-ms", "1000"]
  specialist-1:
    <<: *site-b
    command: ["agent", "--id", "specialist-1", "--role", "specialist", "--fleet", "${FLOTILLA_FLEET:-docker}",
              "--mode", "client", "--connect", "tcp/router-b:7447", "--lease-ms", "1000"]
