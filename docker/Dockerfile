# RobustLab lab server: labd with the dashboard, the presets and the robot description.
#
#   docker build -f docker/Dockerfile -t robustlab .          (from the repository root)
#   docker/test.sh                                            (builds it with docker or podman and checks it)
#
# Build arguments:
#   BASE          the Debian 12 image every stage starts from (an offline build passes a locally
#                 made one, e.g. localhost/debian:bookworm-min: see docker/README.md)
#   JOBS          parallel compile jobs (default 2)
#   NODE_VERSION  Node.js for the dashboard build when the base's own is older than 20 (Debian 12
#                 ships 18; the dashboard's Vite needs 20.19 or newer)
#   REVISION      the source revision (git describe), recorded in the image's labels and environment
#   EXTRA_CA_CERTS  PEM certificates for npm to trust behind a TLS-inspecting proxy (build stage only)
ARG BASE=debian:bookworm-slim

# ---------------------------------------------------------------------------------------------
# The tool chain: compilers, the -dev packages and npm, from scripts/bootstrap.sh's one list.
FROM ${BASE} AS toolchain
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/robustlab
COPY scripts/bootstrap.sh scripts/bootstrap.sh
RUN scripts/bootstrap.sh --deps-only

# ---------------------------------------------------------------------------------------------
# The dashboard: web/dist.
FROM toolchain AS web
ARG NODE_VERSION=20.20.2
# EXTRA_CA_CERTS: PEM certificates npm should trust besides the usual ones (a network whose proxy
# inspects TLS; docker/test.sh passes the host's /usr/local/share/ca-certificates/*.crt).
ARG EXTRA_CA_CERTS=""
COPY web/package.json web/package-lock.json web/
# Node.js 20 from the npm registry's node-linux-<arch> package (the official build) when the
# base's Node.js is too old for Vite; then the dashboard's packages from its lock file.
RUN set -eu; \
    if [ -n "$EXTRA_CA_CERTS" ]; then printf '%s\n' "$EXTRA_CA_CERTS" > /opt/extra-ca.pem; export NODE_EXTRA_CA_CERTS=/opt/extra-ca.pem; fi; \
    if ! node -e 'process.exit(Number(process.versions.node.split(".")[0]) >= 20 ? 0 : 1)'; then \
      case "$(dpkg --print-architecture)" in amd64) arch=x64 ;; arm64) arch=arm64 ;; \
        *) echo "no Node.js $NODE_VERSION package for $(dpkg --print-architecture)" >&2; exit 1 ;; esac; \
      npm install --global --prefix /opt/node --no-audit --no-fund --loglevel=error "node-linux-$arch@$NODE_VERSION"; \
      ln -s "/opt/node/lib/node_modules/node-linux-$arch/bin/node" /usr/local/bin/node; hash -r; \
    fi; \
    echo "Node.js $(node --version)"; \
    cd web && npm ci --no-audit --no-fund --loglevel=error
COPY web/ web/
RUN cd web && echo "building the dashboard with Node.js $(node --version)" && npm run --silent build

# ---------------------------------------------------------------------------------------------
# labd and labctl, built in /opt/robustlab so that their compiled-in defaults (presets, robot
# description, dashboard, arm configuration) are the paths the runtime stage puts them at.
FROM toolchain AS build
ARG JOBS=2
COPY . .
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DROBUSTLAB_BUILD_TESTS=OFF -DROBUSTLAB_BUILD_BENCH=OFF \
 && cmake --build build -j"${JOBS}" --target labd labctl \
 && strip build/bin/labd build/bin/labctl
# What the runtime stage installs: the Debian packages that own the shared libraries labd and
# labctl load (so the runtime list follows the build's, and no -dev package or compiler goes in).
RUN set -eu; \
    for lib in $(ldd build/bin/labd build/bin/labctl | awk '$2 == "=>" && $3 ~ /^\// { print $3 }' | sort -u); do \
      real=$(readlink -f "$lib"); found=""; \
      for f in "$lib" "${lib#/usr}" "/usr${lib}" "$real" "${real#/usr}"; do \
        if owner=$(dpkg -S "$f" 2>/dev/null); then found=${owner%%:*}; break; fi; \
      done; \
      [ -n "$found" ] || { echo "no Debian package owns $lib" >&2; exit 1; }; \
      echo "$found"; \
    done | sort -u > build/runtime-packages.txt; \
    echo "runtime packages:" $(cat build/runtime-packages.txt)
# The installed tree: binaries and the data labd reads.
RUN set -eu; s=/stage/opt/robustlab; \
    mkdir -p "$s/bin" "$s/web" "$s/hardware"; \
    cp build/bin/labd build/bin/labctl "$s/bin/"; \
    cp -r scenarios robots "$s/"; \
    cp -r hardware/config "$s/hardware/"; \
    if [ -d exercises ]; then cp -r exercises "$s/"; fi; \
    if [ -d studies ]; then mkdir -p "$s/studies"; cp studies/*.json "$s/studies/"; fi

# ---------------------------------------------------------------------------------------------
# The runtime image: the shared libraries, labd, labctl, the dashboard and the data; no tool chain.
FROM ${BASE} AS runtime
ARG REVISION=unknown
LABEL org.opencontainers.image.title="RobustLab lab server" \
      org.opencontainers.image.description="labd: simulation and real-arm runs, live plots, run history (SQLite)" \
      org.opencontainers.image.revision="${REVISION}"
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build /opt/robustlab/build/runtime-packages.txt /tmp/runtime-packages.txt
# sqlite3: the online backup of the database (docker/README.md).
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends $(cat /tmp/runtime-packages.txt) sqlite3 >/dev/null \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log /tmp/runtime-packages.txt
# The service user: not root; in dialout for the arm's serial adapter.
RUN groupadd --gid 10001 robustlab \
 && useradd --uid 10001 --gid robustlab --groups dialout --home-dir /var/lib/robustlab --no-create-home \
      --shell /usr/sbin/nologin robustlab \
 && install -d -o robustlab -g robustlab -m 0750 /var/lib/robustlab
COPY --from=build /stage/ /
COPY --from=web /opt/robustlab/web/dist/ /opt/robustlab/web/dist/
ENV PATH=/opt/robustlab/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    ROBUSTLAB_SCENARIOS=/opt/robustlab/scenarios \
    ROBUSTLAB_ROBOTS=/opt/robustlab/robots \
    ROBUSTLAB_REVISION=${REVISION}
USER robustlab
WORKDIR /var/lib/robustlab
# The database (robustlab.db with its -wal and -shm files) lives here: keep it on a volume.
VOLUME ["/var/lib/robustlab"]
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
  CMD bash -c 'exec 3<>/dev/tcp/127.0.0.1/8080 && printf "GET /api/health HTTP/1.0\r\nHost: localhost\r\n\r\n" >&3 && read -r -t 5 _ status _ <&3 && test "$status" = 200'
# Bound to every address of the container: labd's multi-user safe default applies (it starts
# once an admin exists; docker/README.md shows how to create the first one).
CMD ["labd", "--bind", "0.0.0.0", "--port", "8080", "--db", "/var/lib/robustlab/robustlab.db", "--web", "/opt/robustlab/web/dist"]
