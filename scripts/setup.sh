#!/usr/bin/env bash
# Installs the system packages adaptone needs, only when they are missing.
#
# Idempotent: when pkg-config already finds FFmpeg's development libraries and
# libclang is present, it does nothing. Otherwise it runs apt-get once (as root,
# or through sudo) and says why.
#
#   scripts/setup.sh            # libraries needed to build and test
#   scripts/setup.sh --cli      # also the ffmpeg/ffprobe, x265 and mkvmerge CLIs (tests, benchmarks)
#   scripts/setup.sh --slurm    # also Slurm and MUNGE (scripts/slurm-test.sh, the real-Slurm test)
set -euo pipefail

want_cli=0
want_slurm=0
for a in "$@"; do
  case "$a" in
    --cli) want_cli=1 ;;
    --slurm) want_slurm=1 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$a' (expected --cli or --slurm)" >&2; exit 2 ;;
  esac
done

missing=()
need_pkg() { # $1 = apt package, $2 = pkg-config module
  if ! pkg-config --exists "$2" 2>/dev/null; then missing+=("$1"); fi
}

if ! command -v pkg-config >/dev/null 2>&1; then
  missing+=(pkg-config)
fi
need_pkg libavcodec-dev   libavcodec
need_pkg libavformat-dev  libavformat
need_pkg libavutil-dev    libavutil
need_pkg libswscale-dev   libswscale
need_pkg libswresample-dev libswresample
# bindgen (ffmpeg-sys-next) needs libclang.so and clang's builtin headers.
# (libclang-cpp alone is not enough: bindgen loads libclang.so / libclang-N.so.)
if ! compgen -G "/usr/lib/llvm-*/lib/libclang.so*" >/dev/null \
   && ! compgen -G "/usr/lib/llvm-*/lib/libclang-[0-9]*.so*" >/dev/null \
   && ! compgen -G "/usr/lib/*/libclang-[0-9]*.so*" >/dev/null; then
  missing+=(libclang-dev)
fi
if ! command -v cc >/dev/null 2>&1; then missing+=(gcc libc6-dev); fi
# The CLIs that make real-shaped test files (tests/real_files.rs,
# scripts/real-shapes.sh) and run the benchmarks' peers.
if [ "$want_cli" = 1 ]; then
  command -v ffmpeg >/dev/null 2>&1 || missing+=(ffmpeg)
  command -v x265 >/dev/null 2>&1 || missing+=(x265)
  command -v mkvmerge >/dev/null 2>&1 || missing+=(mkvtoolnix)
fi
# A single-node Slurm for scripts/slurm-test.sh (Debian: slurm-wlm 22.05, munge).
if [ "$want_slurm" = 1 ]; then
  { command -v slurmctld && command -v slurmd && command -v sbatch; } >/dev/null 2>&1 || missing+=(slurm-wlm)
  command -v munged >/dev/null 2>&1 || missing+=(munge)
fi

if [ ${#missing[@]} -eq 0 ]; then
  extra=""; [ "$want_cli" = 1 ] && extra=", ffmpeg, x265 and mkvmerge CLIs"
  [ "$want_slurm" = 1 ] && extra="$extra, Slurm and MUNGE"
  echo "setup: system packages present (FFmpeg dev libraries, libclang$extra)."
  exit 0
fi

echo "setup: missing system packages: ${missing[*]}"
echo "setup: installing them with apt-get (Debian/Ubuntu)..."
if ! command -v apt-get >/dev/null 2>&1; then
  echo "setup: apt-get not found. Install the packages above with your system's package manager." >&2
  exit 1
fi
SUDO=""
if [ "$(id -u)" != 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "setup: not root and no sudo: run as root: apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: installed ${missing[*]}."
