#!/usr/bin/env bash
# docker/test.sh: builds the RobustLab image (docker/Dockerfile) with docker or podman, whichever
# works here, then checks it as a department would use it and says what it checked:
#   - the image: its size (goal: under 200 MB), a non-root user, the database volume, the health
#     check, labd bound to 0.0.0.0, no tool chain inside, the shipped data in place;
#   - first start (multi-user): labd bound to 0.0.0.0 refuses to start until an admin exists; the
#     first admin comes from the environment (ROBUSTLAB_INIT_ADMIN, ROBUSTLAB_ADMIN_PASSWORD) with the
#     image's own command; signed in as that admin (POST /api/login, the cookie, GET /api/me) the API
#     adds a student (POST /api/users), who signs in and is refused the admin routes (users, audit)
#     and can still start a run; `labctl users list` in the volume shows both; the audit log names
#     the sign-ins. Without `labctl users` (a single-user build) that is skipped;
#   - the server: GET /api/health, the image's own HEALTHCHECK command, a fast run (POST /api/runs
#     "mode": "fast") ending `completed` and stored, the dashboard's index page and its script, an
#     online backup of the live database with sqlite3 .backup, SIGTERM ending labd cleanly, and a
#     restart on the same volume (the upgrade path: migrations at start) that still has the run.
# Where containers cannot be started (podman run refused, as on a machine whose kernel refuses
# podman's cgroup set-up), the checks run on the built image's file system instead: podman create +
# podman mount, then the image's own command, user, environment and working directory under chroot,
# in a private network namespace (labd listens on its 0.0.0.0:8080 there without touching the host).
#
#   docker/test.sh [--offline] [--verbose]
#     --offline   build from a local Debian base made with debootstrap (no container registry needed)
#     --verbose   stream the build's output (otherwise it goes to build/docker-build.log)
#   Environment: ENGINE=docker|podman, BASE=IMAGE, IMAGE=TAG (default localhost/robustlab:test),
#   JOBS=N (compile jobs, default 2), DEBIAN_MIRROR=URL (for the local base).
# Needs curl and jq on the host; the local base needs debootstrap and root; chroot mode needs root.
set -euo pipefail
cd "$(dirname "$0")/.."

offline=0 verbose=0
for arg in "$@"; do
  case "$arg" in
    --offline) offline=1 ;;
    --verbose) verbose=1 ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "docker/test.sh: unknown option '$arg' (allowed: --offline, --verbose, --help)" >&2; exit 2 ;;
  esac
done

say() { printf 'docker/test.sh: %s\n' "$*"; }
die() { printf 'docker/test.sh: %s\n' "$*" >&2; exit 1; }
passed=0 failed=0
ok() { passed=$((passed + 1)); printf '  ok    %s\n' "$*"; }
bad() { failed=$((failed + 1)); printf '  FAIL  %s\n' "$*"; }
check() { # check "what" command... : ok when the command succeeds
  local what=$1; shift
  if "$@" >/dev/null; then ok "$what"; else bad "$what"; fi
}

for tool in curl jq; do command -v "$tool" >/dev/null || die "needs $tool on this machine (Debian: apt-get install $tool)"; done

# ------------------------------------------------------------------------------------------------
# The engine.
engine=${ENGINE:-}
if [[ -z $engine ]]; then
  if command -v docker >/dev/null && docker info >/dev/null 2>&1; then engine=docker
  elif command -v podman >/dev/null && podman info >/dev/null 2>&1; then engine=podman
  else die "neither docker (with a running engine) nor podman works here (Debian: apt-get install podman)"
  fi
fi
image=${IMAGE:-localhost/robustlab:test}
jobs=${JOBS:-2}
say "engine: $engine ($($engine --version))"

# ------------------------------------------------------------------------------------------------
# The base image: Debian 12. Offline, one made with debootstrap and imported.
local_base=localhost/debian:bookworm-min
have_image() { $engine image inspect "$1" >/dev/null 2>&1; }
make_base() {
  command -v debootstrap >/dev/null || die "making $local_base needs debootstrap (Debian: apt-get install debootstrap)"
  [[ $(id -u) -eq 0 ]] || die "making $local_base needs root (debootstrap)"
  local dir
  dir=$(mktemp -d /var/tmp/robustlab-base.XXXXXX)
  say "making the base $local_base with debootstrap --variant=minbase bookworm (a few minutes)"
  if ! debootstrap --variant=minbase bookworm "$dir/root" "${DEBIAN_MIRROR:-http://deb.debian.org/debian}" >"$dir/debootstrap.log" 2>&1; then
    tail -20 "$dir/debootstrap.log" >&2
    rm -rf "$dir"
    die "debootstrap failed"
  fi
  local r=$dir/root
  # Slim, as Debian's -slim images are: no manuals, documentation or translations, no apt lists.
  cat >"$r/etc/dpkg/dpkg.cfg.d/slim" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/locale/*
EOF
  find "$r/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete
  rm -rf "$r/usr/share/man/"* "$r/usr/share/info/"* "$r/usr/share/locale/"* "$r/var/lib/apt/lists/"* \
    "$r/var/cache/apt/"*.bin "$r/var/cache/apt/archives/"*.deb "$r/var/log/"*.log "$r/etc/apt/sources.list"
  cat >"$r/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: ${DEBIAN_MIRROR:-http://deb.debian.org/debian}
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  tar -C "$r" -c . | $engine import --change 'CMD ["/bin/bash"]' - "$local_base" >"$dir/import.log" 2>&1 ||
    { cat "$dir/import.log" >&2; rm -rf "$dir"; die "$engine import failed"; }
  rm -rf "$dir"
  say "made $local_base ($($engine image inspect --format '{{.Size}}' "$local_base" | awk '{printf "%.0f MB", $1/1e6}'))"
}
base=${BASE:-}
if [[ -z $base ]]; then
  if ((offline)); then base=$local_base
  elif have_image debian:bookworm-slim; then base=debian:bookworm-slim
  elif have_image "$local_base"; then base=$local_base
  elif timeout 120 $engine pull -q docker.io/library/debian:bookworm-slim >/dev/null 2>&1; then base=debian:bookworm-slim
  else say "debian:bookworm-slim cannot be pulled: using a local base"; base=$local_base
  fi
fi
if [[ $base == "$local_base" ]] && ! have_image "$local_base"; then make_base; fi
say "base: $base"

# ------------------------------------------------------------------------------------------------
# The build.
revision=$(git describe --always --dirty 2>/dev/null || echo unknown)
build_args=(build -f docker/Dockerfile -t "$image" --build-arg "BASE=$base" --build-arg "JOBS=$jobs"
  --build-arg "REVISION=$revision")
# podman: the Docker image format keeps HEALTHCHECK (OCI images have no such field); chroot
# isolation builds where podman's default runtime cannot start containers.
if [[ $engine == podman ]]; then build_args+=(--format docker --isolation "${BUILDAH_ISOLATION:-chroot}" --jobs 2); fi
# Certificates this machine trusts locally (a proxy that inspects TLS): npm in the build needs them.
shopt -s nullglob
local_cas=(/usr/local/share/ca-certificates/*.crt)
shopt -u nullglob
if ((${#local_cas[@]})); then
  build_args+=(--build-arg "EXTRA_CA_CERTS=$(cat "${local_cas[@]}")")
  say "passing ${#local_cas[@]} local CA certificate(s) from /usr/local/share/ca-certificates to the build (for npm)"
fi
mkdir -p build
build_log=build/docker-build.log
say "building $image (revision $revision; compiles labd and labctl: long on 2 cores; log: $build_log)"
t0=$(date +%s)
if ((verbose)); then
  $engine "${build_args[@]}" . 2>&1 | tee "$build_log"; rc=${PIPESTATUS[0]}
else
  rc=0; $engine "${build_args[@]}" . >"$build_log" 2>&1 || rc=$?
fi
if ((rc != 0)); then
  tail -40 "$build_log" >&2
  die "the build failed (exit $rc); the whole output is in $build_log"
fi
say "built in $(($(date +%s) - t0)) s"

# ------------------------------------------------------------------------------------------------
# Where the checks run: a container, or the image's file system under chroot.
tmp=$(mktemp -d /tmp/robustlab-docker-test.XXXXXX)
name=robustlab-test-$$
vol=robustlab-test-$$
mode="" mnt="" ctr="" labd_pid="" url=""
labd_env=()  # NAME=VALUE for the next start_labd (the first admin from the environment)
cleanup() {
  set +e
  if [[ $mode == container ]]; then
    $engine rm -f "$name" >/dev/null 2>&1
    $engine volume rm -f "$vol" >/dev/null 2>&1
  elif [[ $mode == chroot ]]; then
    if [[ -n $labd_pid ]]; then kill -KILL "$labd_pid" 2>/dev/null; wait "$labd_pid" 2>/dev/null; fi
    $engine umount "$ctr" >/dev/null 2>&1
    $engine rm -f "$ctr" >/dev/null 2>&1
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT

inspect=$($engine image inspect "$image")
cfg() { jq -r ".[0].Config$1" <<<"$inspect"; }
img_user=$(cfg .User)
img_wd=$(cfg .WorkingDir)
mapfile -t img_env < <(cfg '.Env[]')
mapfile -t img_cmd < <(cfg '.Cmd[]')
health_test=$(jq -c '.[0].Config.Healthcheck.Test // .[0].Healthcheck.Test // .[0].HealthCheck.Test // empty' <<<"$inspect")
db=/var/lib/robustlab/robustlab.db

if probe=$(timeout 120 $engine run --rm "$image" true 2>&1); then
  mode=container
  $engine volume create "$vol" >/dev/null
  say "checks run in containers (volume $vol)"
else
  [[ $engine == podman ]] || die "$engine cannot start the image: $probe"
  [[ $(id -u) -eq 0 ]] || die "podman cannot start containers here ($probe) and the chroot checks need root"
  mode=chroot
  ctr=$($engine create "$image")
  mnt=$($engine mount "$ctr")
  uid=$(awk -F: -v u="$img_user" '$1 == u || $3 == u { print $3 }' "$mnt/etc/passwd")
  gid=$(awk -F: -v u="$img_user" '$1 == u || $3 == u { print $4 }' "$mnt/etc/passwd")
  home=$(awk -F: -v u="$img_user" '$1 == u || $3 == u { print $6 }' "$mnt/etc/passwd")
  user_name=$(awk -F: -v u="$img_user" '$1 == u || $3 == u { print $1 }' "$mnt/etc/passwd")
  groups=$(awk -F: -v u="$user_name" -v g="$gid" '$3 == g || ("," $4 ",") ~ ("," u ",") { printf "%s%s", s, $3; s = "," }' "$mnt/etc/group")
  say "podman cannot start containers here (podman run: $( (grep -m1 '^Error' <<<"$probe" || tail -1 <<<"$probe") | cut -c1-160))"
  say "so the checks run on the image's file system: podman create + podman mount ($mnt), the image's"
  say "command, user ($img_user = $uid:$gid, groups $groups), environment and working directory under chroot,"
  say "in a private network namespace"
fi

# in_chroot [--net] [--exec] -- CMD...: CMD in the mounted image as the image's user, with its
# environment and working directory, /dev and /proc mounted in a private mount namespace; --net: in a
# new network namespace (its loopback brought up); --exec: replacing this shell (for a background
# labd whose pid is then labd's own). Without --net it enters labd's network namespace when labd runs.
chroot_inner='n=$1; shift; envs=("${@:1:n}"); shift "$n"
if [[ -n $RL_NET ]]; then ip link set lo up || exit 125; fi
mount --rbind /dev "$RL_ROOT/dev" && mount -t proc proc "$RL_ROOT/proc" || exit 125
exec chroot --userspec="$RL_USER" --groups="$RL_GROUPS" "$RL_ROOT" /usr/bin/env -i "${envs[@]}" HOME="$RL_HOME" \
  /bin/sh -c '\''cd "$0" && exec "$@"'\'' "$RL_WD" "$@"'
in_chroot() {
  local net=0 ex=0
  while [[ $1 != -- ]]; do case $1 in --net) net=1 ;; --exec) ex=1 ;; esac; shift; done
  shift
  local cmd=(env RL_ROOT="$mnt" RL_USER="$uid:$gid" RL_GROUPS="$groups" RL_HOME="$home" RL_WD="$img_wd")
  local opts=(--mount --propagation private)
  if ((net)); then cmd+=(RL_NET=1); opts+=(--net)
  elif [[ -n $labd_pid ]] && alive "$labd_pid"; then cmd=(nsenter --net="/proc/$labd_pid/ns/net" -- "${cmd[@]}")
  fi
  cmd+=(unshare "${opts[@]}" -- bash -c "$chroot_inner" _ "${#img_env[@]}" "${img_env[@]}" "$@")
  if ((ex)); then exec "${cmd[@]}"; else "${cmd[@]}"; fi
}
# in_image CMD...: a one-off command in the image on the database volume (like docker compose run).
in_image() {
  if [[ $mode == container ]]; then $engine run --rm -i -v "$vol:/var/lib/robustlab" "$image" "$@"
  else in_chroot -- "$@"; fi
}

# labd: started with the image's own command; its output goes to $tmp/labd.log.
start_labd() {
  : >"$tmp/labd.log"
  if [[ $mode == container ]]; then
    $engine rm -f "$name" >/dev/null 2>&1 || true
    local envs=()
    for e in "${labd_env[@]}"; do envs+=(-e "$e"); done
    $engine run -d --name "$name" "${envs[@]}" -v "$vol:/var/lib/robustlab" -p 127.0.0.1::8080 "$image" >/dev/null
    url="http://$($engine port "$name" 8080 | head -1 | sed 's/0\.0\.0\.0/127.0.0.1/')"
  else
    in_chroot --net --exec -- env "${labd_env[@]}" "${img_cmd[@]}" >"$tmp/labd.log" 2>&1 &
    labd_pid=$!
    url=http://127.0.0.1:8080
  fi
}
alive() { # alive PID: running, not a zombie
  local st
  st=$(sed 's/.*) //' "/proc/$1/stat" 2>/dev/null | cut -d' ' -f1) || return 1
  [[ -n $st && $st != Z && $st != X ]]
}
labd_running() {
  if [[ $mode == container ]]; then [[ $($engine inspect -f '{{.State.Running}}' "$name" 2>/dev/null) == true ]]
  else [[ -n $labd_pid ]] && alive "$labd_pid"; fi
}
labd_log() { if [[ $mode == container ]]; then $engine logs "$name" 2>&1; else cat "$tmp/labd.log"; fi; }
# reap_labd: labd has ended; its exit code goes to $labd_rc. (Not in a $(...) subshell: wait needs
# this shell, labd's parent.)
reap_labd() {
  if [[ $mode == container ]]; then
    labd_rc=$($engine inspect -f '{{.State.ExitCode}}' "$name")
  else
    labd_rc=0
    wait "$labd_pid" || labd_rc=$?
    labd_pid=""
  fi
}
stop_labd() { # SIGTERM (docker stop), then reap_labd
  if [[ $mode == container ]]; then $engine stop -t 30 "$name" >/dev/null
  else kill -TERM "$labd_pid"; fi
  reap_labd
}
wait_exit() { # wait_exit SECONDS: labd ended by itself within SECONDS (then reaped)
  local i
  for i in $(seq $(($1 * 10))); do
    if ! labd_running; then reap_labd; return 0; fi
    sleep 0.1
  done
  return 1
}

# http METHOD PATH [JSON]: the status code on stdout, the body in $tmp/body, the headers in
# $tmp/headers, cookies in $tmp/${jar:-jar} (jar=student http ...: another browser).
http() {
  local ns=() j="$tmp/${jar:-jar}"
  [[ $mode == chroot ]] && ns=(nsenter --net="/proc/$labd_pid/ns/net" --)
  local args=(-sS -o "$tmp/body" -D "$tmp/headers" -w '%{http_code}' -X "$1" -b "$j" -c "$j" --max-time 30
    -H "Origin: $url")
  [[ $# -ge 3 ]] && args+=(-H 'Content-Type: application/json' --data "$3")
  "${ns[@]}" curl "${args[@]}" "$url$2" 2>"$tmp/curl.err" || echo 000
}
wait_health() {
  local i
  for i in $(seq 600); do
    labd_running || return 1
    [[ $(http GET /api/health) == 200 ]] && return 0
    sleep 0.1
  done
  return 1
}

# ------------------------------------------------------------------------------------------------
echo
say "the image"
size=$($engine image inspect --format '{{.Size}}' "$image")
size_mb=$(awk -v s="$size" 'BEGIN { printf "%.1f", s / 1e6 }')
check "runtime image is $size_mb MB (goal: under 200 MB)" test "$size" -lt 200000000
check "runs as a non-root user ($img_user)" bash -c '[[ -n $0 && $0 != root && $0 != 0 ]]' "$img_user"
check "declares the database volume /var/lib/robustlab" \
  jq -e '.[0].Config.Volumes | has("/var/lib/robustlab")' <<<"$inspect"
check "has a HEALTHCHECK on /api/health" grep -q /api/health <<<"$health_test"
check "starts labd bound to 0.0.0.0 with the database on the volume (${img_cmd[*]})" \
  bash -c '[[ $0 == *"labd --bind 0.0.0.0"* && $0 == *"--db /var/lib/robustlab/"* ]]' "${img_cmd[*]}"
check "carries no tool chain (no gcc, g++, cmake, make, node, npm, headers)" in_image /bin/sh -c \
  'for f in /usr/bin/gcc /usr/bin/g++ /usr/bin/c++ /usr/bin/cmake /usr/bin/make /usr/bin/node /usr/bin/npm /usr/local/bin/node /usr/include/eigen3 /usr/include/boost; do test ! -e "$f" || { echo "found $f" >&2; exit 1; }; done'
check "ships labd, labctl, the dashboard, the presets, the robot description and the arm configuration" \
  in_image /bin/sh -c 'test -x /opt/robustlab/bin/labd && test -x /opt/robustlab/bin/labctl &&
    test -f /opt/robustlab/web/dist/index.html && test -f /opt/robustlab/robots/cool_arm.urdf &&
    test -f /opt/robustlab/hardware/config/cool_arm.json && ls /opt/robustlab/scenarios/*.json >/dev/null'
if [[ -d exercises ]]; then check "ships exercises/" in_image test -d /opt/robustlab/exercises; fi
want=$(ls scenarios/*.json | wc -l)
got=$(in_image labctl scenarios --json 2>"$tmp/err" | jq length || echo 0)
check "labctl in the image finds the $want presets ($got)" test "$got" -eq "$want"

echo
say "first start"
multi=0
if in_image labctl users --help >"$tmp/users-help" 2>&1 && grep -q add "$tmp/users-help"; then multi=1; fi
password="docker-test-$RANDOM$RANDOM"
if ((multi)); then
  say "labctl has 'users': multi-user path (first admin in the volume, then signed in)"
  start_labd
  if wait_exit 30; then
    check "labd bound to 0.0.0.0 refuses to start without an admin (exit $labd_rc: $(labd_log | tail -1))" test "$labd_rc" -ne 0
  else
    bad "labd bound to 0.0.0.0 refuses to start without an admin (it is still running after 30 s)"
    stop_labd
  fi
  no_account_yet() { in_image labctl users list --db "$db" >"$tmp/users-list" 2>&1 && ! grep -qw admin "$tmp/users-list"; }
  check "labctl users list --db $db: no account in the volume yet" no_account_yet
  # The first admin from the environment, with the image's own command (docker run -e ...).
  labd_env=(ROBUSTLAB_INIT_ADMIN=admin "ROBUSTLAB_ADMIN_PASSWORD=$password")
else
  say "labctl in this build has no 'users' command: single-user path (labd runs without sign-in;"
  say "the first-admin and sign-in checks are skipped)"
fi

echo
say "the server"
start_labd
if ! wait_health; then
  labd_log | tail -20
  bad "labd answers /api/health within 60 s"
  say "$passed passed, $failed failed"
  exit 1
fi
check "GET /api/health: 200 with status ok ($(cat "$tmp/body"))" jq -e '.status == "ok"' "$tmp/body"
if [[ $mode == container ]]; then
  if [[ $engine == podman ]]; then
    check "the image's HEALTHCHECK passes (podman healthcheck run)" $engine healthcheck run "$name"
  else
    hs=""
    for _ in $(seq 90); do
      hs=$($engine inspect -f '{{.State.Health.Status}}' "$name"); [[ $hs == healthy ]] && break; sleep 1
    done
    check "the image's HEALTHCHECK reports healthy ($hs)" test "$hs" = healthy
  fi
else
  # Docker's forms: ["CMD-SHELL", "command"] or ["CMD", argv...].
  mapfile -t hc < <(jq -r 'if .[0] == "CMD-SHELL" then "/bin/sh", "-c", .[1] elif .[0] == "CMD" then .[1:][] else empty end' <<<"${health_test:-[]}")
  if ((${#hc[@]})); then
    check "the image's HEALTHCHECK command passes against labd" in_image "${hc[@]}"
  else
    bad "the image's HEALTHCHECK command passes against labd (the image has none)"
  fi
fi
run='{"scenario": "ch2-cool-tracking", "controller": "iadsc", "mode": "fast"}'
if ((multi)); then
  check "labd made the first admin from the environment ($(labd_log | grep -m1 "created admin" || echo "no such line"))" \
    bash -c 'grep -q "created admin .admin. with the password from ROBUSTLAB_ADMIN_PASSWORD" <<<"$0"' "$(labd_log)"
  labd_env=()
  code=$(http POST /api/runs "$run")
  check "POST /api/runs without signing in is refused ($code)" bash -c '[[ $0 == 401 || $0 == 403 ]]' "$code"
  code=$(http POST /api/login '{"user": "admin", "password": "wrong"}')
  check "POST /api/login with a wrong password is refused ($code)" bash -c '[[ $0 == 401 || $0 == 403 ]]' "$code"
  code=$(http POST /api/login "$(jq -nc --arg p "$password" '{user: "admin", password: $p}')")
  check "POST /api/login as the first admin: $code and a session cookie" \
    bash -c '[[ $0 == 200 ]] && grep -qi "^set-cookie:" "$1"' "$code" "$tmp/headers"
  code=$(http GET /api/me)
  check "GET /api/me with the cookie: $code, user admin, role admin" jq -e '.user.name == "admin" and .user.role == "admin"' "$tmp/body"
  student_pw="student-$RANDOM$RANDOM"
  code=$(http POST /api/users "$(jq -nc --arg p "$student_pw" '{name: "stu1", role: "student", password: $p}')")
  check "POST /api/users as admin adds student stu1 ($code)" test "$code" = 201
  rm -f "$tmp/student"
  code=$(jar=student http POST /api/login "$(jq -nc --arg p "$student_pw" '{user: "stu1", password: $p}')")
  check "stu1 signs in in another browser ($code)" test "$code" = 200
  code=$(jar=student http GET /api/me)
  check "GET /api/me as stu1: role student ($code)" jq -e '.user.name == "stu1" and .user.role == "student"' "$tmp/body"
  code=$(jar=student http GET /api/users)
  check "GET /api/users as stu1 is refused: an admin route ($code, $(jq -r .detail "$tmp/body" 2>/dev/null))" test "$code" = 403
  code=$(jar=student http POST /api/users '{"name": "mallory", "role": "admin", "password": "abcdefgh1234"}')
  check "POST /api/users as stu1 (making an admin) is refused ($code)" test "$code" = 403
  code=$(jar=student http GET /api/audit)
  check "GET /api/audit as stu1 is refused ($code)" test "$code" = 403
  code=$(jar=student http POST /api/runs "$run")
  check "stu1 may start a simulation run ($code)" test "$code" = 201
  code=$(http GET '/api/audit?action=login')
  check "the audit log (as admin) names both sign-ins ($code)" \
    jq -e '[.rows[]?.user] | (index("admin") != null and index("stu1") != null)' "$tmp/body"
  users_in_volume() { in_image labctl users list --json --db "$db" >"$tmp/users-list" 2>&1 &&
    jq -e '[.[].name] | sort == ["admin", "stu1"]' "$tmp/users-list"; }
  check "labctl users list in the volume (labd running): admin and stu1" users_in_volume
fi
code=$(http POST /api/runs "$run")
id=$(jq -r '.id // empty' "$tmp/body" 2>/dev/null || true)
check "POST /api/runs (ch2-cool-tracking, iadsc, mode fast): $code, run ${id:-?}" test "$code" = 201 -a -n "$id"
status="" stored=false
for _ in $(seq 600); do
  [[ -n $id ]] || break
  [[ $(http GET "/api/runs/$id") == 200 ]] || break
  status=$(jq -r .status "$tmp/body") stored=$(jq -r .stored "$tmp/body")
  [[ $status != running && $stored == true ]] && break
  sleep 0.5
done
samples=$(jq -r '.samples // 0' "$tmp/body" 2>/dev/null || echo 0)
check "the fast run ends completed and stored ($status, stored $stored, $samples samples, metrics: $(jq -c '[.metrics[]?.name]' "$tmp/body" 2>/dev/null))" \
  bash -c '[[ $0 == completed && $1 == true && $2 -gt 0 ]]' "$status" "$stored" "$samples"
if [[ -d exercises ]]; then
  want_ex=$(find exercises -mindepth 1 -maxdepth 1 -type d -name '[0-9]*' | wc -l)
  code=$(http GET /api/exercises)
  got_ex=$(jq '.exercises | length' "$tmp/body" 2>/dev/null || echo 0)
  check "GET /api/exercises: $code, $got_ex exercises served (the repository has $want_ex)" test "$code" = 200 -a "$got_ex" -eq "$want_ex"
fi
if [[ -f studies/ch2-smc-grid.json ]]; then
  check "ships the example studies" in_image test -f /opt/robustlab/studies/ch2-smc-grid.json
  small=$(jq -c '.id = "docker-test" | .design.gains.k.steps = 2 | .design.gains.W.steps = 2' studies/ch2-smc-grid.json)
  code=$(http POST /api/studies "$small")
  sid=$(jq -r '.id // .study // empty' "$tmp/body" 2>/dev/null || true)
  sstatus="" sdone=0
  for _ in $(seq 240); do
    [[ -n $sid ]] || break
    [[ $(http GET "/api/studies/$sid") == 200 ]] || break
    sstatus=$(jq -r .status "$tmp/body") sdone=$(jq -r '.done // 0' "$tmp/body")
    [[ $sstatus == complete ]] && break
    sleep 0.5
  done
  check "POST /api/studies (ch2-smc-grid on a 2 × 2 grid): $code, study ${sid:-?} ends $sstatus with $sdone runs" \
    bash -c '[[ $0 == 202 && $1 == complete && $2 -eq 4 ]]' "$code" "$sstatus" "$sdone"
fi
code=$(http GET /)
cp "$tmp/body" "$tmp/index.html"
script=$(grep -o 'src="\.\{0,1\}/assets/[^"]*\.js"' "$tmp/index.html" | head -1 | sed 's/^src="\.\{0,1\}//; s/"$//' || true)
check "GET /: $code, the dashboard's index page (title RobustLab, script $script)" \
  bash -c '[[ $0 == 200 ]] && grep -q "<title>RobustLab</title>" "$1" && [[ -n $2 ]]' "$code" "$tmp/index.html" "$script"
if [[ -n $script ]]; then
  code=$(http GET "$script")
  check "GET $script: $code, $(wc -c <"$tmp/body") bytes" test "$code" = 200 -a -s "$tmp/body"
fi
backup=/var/lib/robustlab/backup-test.db
if in_image sqlite3 "$db" ".backup $backup" 2>"$tmp/err"; then
  answer=$(in_image sqlite3 "$backup" 'PRAGMA integrity_check; SELECT count(*) FROM runs;' 2>&1 | tr '\n' ' ')
  live=$(in_image sqlite3 "$db" 'SELECT count(*) FROM runs;' 2>&1)
  # every run so far (the student's, the fast run, the study's stored best runs) is in the copy
  check "sqlite3 .backup of the live database: integrity and runs ($answer; the live database has $live)" \
    test "$answer" = "ok $live "
  in_image rm -f "$backup"
else
  bad "sqlite3 .backup of the live database ($(cat "$tmp/err"))"
fi
stop_labd
check "SIGTERM (docker stop) ends labd with exit 0 ($labd_rc)" test "$labd_rc" = 0

echo
say "restart on the same volume (the upgrade path: labd applies its migrations at every start)"
rm -f "$tmp/jar"
start_labd
if wait_health; then
  ok "labd starts again on the volume"
  if ((multi)); then http POST /api/login "$(jq -nc --arg p "$password" '{user: "admin", password: $p}')" >/dev/null; fi
  code=$(http GET "/api/runs/$id")
  check "run $id is still there after the restart ($code, $(jq -r .status "$tmp/body" 2>/dev/null))" \
    jq -e '.status == "completed"' "$tmp/body"
  stop_labd
  check "labd stops cleanly again ($labd_rc)" test "$labd_rc" = 0
else
  labd_log | tail -20
  bad "labd starts again on the volume"
fi

echo
say "checked in $mode mode with $engine; image $image ($size_mb MB), revision $revision"
say "$passed passed, $failed failed"
((failed == 0))
