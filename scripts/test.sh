#!/usr/bin/env bash
# Runs the whole test suite (or the tests named in the arguments).  Starts the PulseAudio null sink that the live
# audio tests use as the robot's microphone, and stops it afterwards.
set -uo pipefail
cd "$(dirname "$0")/.."
started_pulse=""
if command -v pulseaudio >/dev/null && ! pactl info >/dev/null 2>&1; then
  ./scripts/null_sink.sh start && started_pulse=1
fi
# Two workers (pytest-xdist; tests that share the null sink go to one of them, see tests/conftest.py), and no
# test may run longer than HRC_TEST_TIMEOUT_S (pytest-timeout): generous, for a loaded machine.
.venv/bin/python -m pytest -q -n "${HRC_TEST_WORKERS:-2}" --dist loadgroup --timeout="${HRC_TEST_TIMEOUT_S:-600}" "$@"
rc=$?
[ -n "$started_pulse" ] && ./scripts/null_sink.sh stop
exit $rc
