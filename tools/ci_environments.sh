#!/usr/bin/env bash
# The Python tests again where machines differ (`make test-env`; .ci/run calls it after
# `make test`), so a test that passes on one machine and fails on another fails here first:
#
# 1. the command-line tests with a long TMPDIR (long paths in messages) and COLUMNS 40 and 200
#    (rich wraps at the terminal's width or $COLUMNS; without a terminal, 80);
# 2. the whole Python suite with COLUMNS unset and a long TMPDIR, in the C locale, without a
#    network (its own network namespace, loopback only), as a non-root user whose home is
#    read-only.
#
# Step 2 needs root (useradd, unshare); it is refused, not skipped, without it.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
pytest=("$repo/.venv/bin/python" -m pytest -q -p no:cacheprovider)
cli_tests=(tests/test_cli.py tests/test_experiment.py tests/test_experiment_safety.py tests/test_tilt.py
    tests/test_ranges.py tests/test_runs.py tests/test_perception.py)
long_name="a-temporary-directory-with-a-long-name-as-on-a-shared-ci-runner/and-one-level-deeper"

base=$(mktemp -d /tmp/coham-env.XXXXXX)
chmod 755 "$base"
trap 'rm -rf "$base"' EXIT
long="$base/$long_name"
mkdir -p "$long"

for cols in 40 200; do
    echo "== command-line tests: TMPDIR of ${#long} characters, COLUMNS $cols"
    env COLUMNS="$cols" TMPDIR="$long" "${pytest[@]}" -m "not jsbsim" "${cli_tests[@]}"
done

if [ "$(id -u)" != 0 ]; then
    echo "make test-env: the run as another user needs root (useradd, unshare)" >&2
    exit 1
fi
user=coham-ci
id "$user" >/dev/null 2>&1 || useradd --system --no-create-home --shell /usr/sbin/nologin "$user"
home="$base/home" tmp="$base/tmp/$long_name"
mkdir -p "$home/.cache" "$tmp"
chmod -R 555 "$home"  # read-only, even for its owner's caches
chmod -R 755 "$base/tmp"
chown "$user" "$tmp"
# The interpreter lives under /root (mode 700 here): in the run's own mount namespace /root is a
# directory that holds only the interpreter (.pyenv) and that the user may traverse. Nothing
# changes outside the namespace.
view="$base/root-view"
mkdir -p "$view/.pyenv"
chmod 711 "$view"
echo "== the whole Python suite: user $user, read-only HOME, LC_ALL=C, no network, COLUMNS unset, TMPDIR of ${#tmp} characters"
unshare --mount --net --propagation private bash -euc '
    ip link set lo up
    # A second loopback address: glibc'"'"'s getaddrinfo(AI_ADDRCONFIG), which JSBSim'"'"'s socket
    # output uses, resolves nothing on a host whose only IPv4 address is 127.0.0.1, so JSBSim
    # would send nothing (as on a real machine with no interface up). Still loopback only.
    ip addr add 127.0.0.2/32 dev lo
    if [ -d /root/.pyenv ]; then
        mount --bind /root/.pyenv "$4/.pyenv"
        case "$1" in /root/*)  # a checkout under /root too
            mkdir -p "$4/${1#/root/}" && mount --bind "$1" "$4/${1#/root/}" ;;
        esac
        mount --rbind "$4" /root
    fi
    cd "$1"
    setpriv --reuid="$2" --regid="$2" --clear-groups test -r "$1/pyproject.toml" -a -x "$1/.venv/bin/python" || {
        echo "make test-env: user $2 cannot reach the checkout $1 (a folder above it is private)" >&2
        exit 1
    }
    exec setpriv --reuid="$2" --regid="$2" --clear-groups \
        env -i PATH=/usr/local/bin:/usr/bin:/bin HOME="$3" TMPDIR="$5" LC_ALL=C LANG=C \
        "$1/.venv/bin/python" -m pytest -q -p no:cacheprovider
' bash "$repo" "$user" "$home" "$view" "$tmp"
