#!/usr/bin/env bash
# The system packages the test suite needs: OSMesa (MuJoCo's offscreen renders), Debian's
# chromium (the browser tests) and tmux (the terminal client's test). Installed with apt-get
# where this machine allows it; otherwise this stops at once with the exact command to run.
set -euo pipefail
need=()
ldconfig -p 2>/dev/null | grep -q libOSMesa || need+=(libosmesa6)
command -v chromium >/dev/null || need+=(chromium)
command -v tmux >/dev/null || need+=(tmux)
[ ${#need[@]} -eq 0 ] && exit 0
cmd="apt-get update && apt-get install -y ${need[*]}"
if ! command -v apt-get >/dev/null; then
  echo "make test needs ${need[*]} and this machine has no apt-get: install them, then run make test again" >&2
  exit 1
fi
sudo=""
if [ "$(id -u)" != 0 ]; then
  if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then sudo="sudo"; else
    echo "make test needs ${need[*]}: run  sudo sh -c '$cmd'  then make test again" >&2
    exit 1
  fi
fi
echo "installing ${need[*]} for the tests (apt-get)..." >&2
if ! ($sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}") >/dev/null; then
  echo "apt-get could not install ${need[*]}: run  sudo sh -c '$cmd'  and read its error" >&2
  exit 1
fi
