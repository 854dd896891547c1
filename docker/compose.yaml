# RobustLab lab server (docker/README.md):
#   docker compose -f docker/compose.yaml build
#   docker compose -f docker/compose.yaml run --rm labd labctl users add admin --role admin --db /var/lib/robustlab/robustlab.db
#   docker compose -f docker/compose.yaml up -d
# The commented parts are ready to enable: the real arm's serial adapter, the camera, and TLS
# (a reverse proxy with its own certificates, or labd with certificate files).
name: robustlab

services:
  labd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      # args:
      #   BASE: localhost/debian:bookworm-min   # an offline build from a local base (docker/README.md)
    image: robustlab:latest
    restart: unless-stopped
    # A minimal init as PID 1: forwards SIGTERM to labd and reaps what it starts.
    init: true
    ports:
      # host:container. Behind the reverse proxy below, publish it on the loopback only:
      # "127.0.0.1:8080:8080", or remove it (the proxy reaches labd over the compose network).
      - "8080:8080"
    volumes:
      - robustlab-data:/var/lib/robustlab
      # - ./cool_arm.json:/etc/robustlab/cool_arm.json:ro  # the real arm: its calibrated configuration
      # - ./tls:/etc/robustlab/tls:ro                      # TLS in labd: fullchain.pem, privkey.pem (readable by uid 10001)
    # labd stops running runs and stores them on SIGTERM before it exits.
    stop_grace_period: 30s
    # The image's command, with every option spelled out so that the ones below can be added:
    command:
      - labd
      - --bind=0.0.0.0
      - --port=8080
      - --db=/var/lib/robustlab/robustlab.db
      - --web=/opt/robustlab/web/dist
      # The real arm (with devices: and group_add: below):
      # - --hardware=/dev/ttyUSB0
      # - --arm-config=/etc/robustlab/cool_arm.json      # its calibrated configuration (volume above)
      # The camera (the camera service below), relayed to signed-in users only:
      # - --camera=http://camera:8081/stream
      # TLS in labd itself (the tls volume above; then browse https://HOST:8080/):
      # - --tls-cert=/etc/robustlab/tls/fullchain.pem
      # - --tls-key=/etc/robustlab/tls/privkey.pem

    # --- The real arm: the USB serial adapter (USB2Dynamixel / U2D2), with the --hardware option and
    # the cool_arm.json volume above. A stable name for the adapter: ls -l /dev/serial/by-id/ on the host.
    # devices:
    #   - /dev/serial/by-id/usb-FTDI_USB__-__Serial_Converter_XXXXXXXX-if00-port0:/dev/ttyUSB0
    # group_add:
    #   - dialout    # the container's dialout (20); if the host's device has another group, its
    #                # number instead: stat -c %g /dev/ttyUSB0

    # --- TLS with certificate files in labd (the tls volume and the options above) ------------------
    # The image's HEALTHCHECK speaks plain HTTP; with labd serving HTTPS only, turn it off:
    # healthcheck:
    #   disable: true

  # --- The camera: ustreamer (Debian's package) serving MJPEG to labd on the compose network -------
  # camera:
  #   build:
  #     context: .
  #     dockerfile_inline: |
  #       FROM debian:bookworm-slim
  #       RUN apt-get update && apt-get install -y --no-install-recommends ustreamer && rm -rf /var/lib/apt/lists/*
  #       USER nobody
  #   command: ["ustreamer", "--device=/dev/video0", "--host=0.0.0.0", "--port=8081",
  #             "--resolution=1280x720", "--desired-fps=15"]
  #   devices:
  #     - /dev/video0:/dev/video0
  #   group_add:
  #     - video
  #   restart: unless-stopped
  #   # no ports: only labd reads the stream; users see it through labd, signed in.

  # --- TLS with a reverse proxy: Caddy (certificates from Let's Encrypt, or your own files) -------
  # proxy:
  #   image: caddy:2
  #   restart: unless-stopped
  #   ports:
  #     - "80:80"
  #     - "443:443"
  #   configs:
  #     - source: caddyfile
  #       target: /etc/caddy/Caddyfile
  #   volumes:
  #     - caddy-data:/data
  #     # - ./tls:/etc/caddy/tls:ro     # your own certificate files (see the Caddyfile below)
  #   depends_on:
  #     - labd

# configs:
#   caddyfile:
#     content: |
#       lab.example.org {
#         # tls /etc/caddy/tls/fullchain.pem /etc/caddy/tls/privkey.pem   # your own files
#         reverse_proxy labd:8080
#       }

volumes:
  robustlab-data:
  # caddy-data:
