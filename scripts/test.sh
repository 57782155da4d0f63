#!/usr/bin/env bash
# Runs the whole test suite.  Starts the PulseAudio null sink that the live
# audio tests use as the robot's microphone, and stops it afterwards.
set -uo pipefail
cd "$(dirname "$0")/.."
started_pulse=""
if command -v pulseaudio >/dev/null && ! pactl info >/dev/null 2>&1; then
  ./scripts/null_sink.sh start && started_pulse=1
fi
.venv/bin/python -m pytest -q "$@"
rc=$?
[ -n "$started_pulse" ] && ./scripts/null_sink.sh stop
exit $rc
