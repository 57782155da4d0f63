#!/usr/bin/env bash
# start|stop a PulseAudio daemon whose only sink is a null sink named
# robot_ear; its monitor is the default source, so whatever is played into
# the sink is what the robot's "microphone" hears.  Works with no sound card.
set -euo pipefail
case "${1:-}" in
  start)
    pulseaudio -D --exit-idle-time=-1 --disallow-exit -n \
      --load="module-null-sink sink_name=robot_ear" \
      --load="module-native-protocol-unix" --load="module-always-sink" 2>/dev/null || true
    for _ in $(seq 50); do pactl info >/dev/null 2>&1 && break; sleep 0.1; done
    pactl set-default-sink robot_ear
    pactl set-default-source robot_ear.monitor
    ;;
  stop) pulseaudio -k 2>/dev/null || true ;;
  *) echo "usage: $0 start|stop" >&2; exit 2 ;;
esac
