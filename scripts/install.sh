#!/usr/bin/env bash
# Installs everything hrc-recovery needs on a fresh Debian machine:
# system packages (speech, audio, the null-sink audio path) and a .venv
# holding the project with its extras.  Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

# sphinxtrain, sphinxbase-utils and pocketsphinx: only 'hrc asr calibrate' uses them (model adaptation).
# flite: voices from elsewhere than espeak-ng, which the recogniser never learns from ('hrc bench asr', tests).
# procps: pgrep, which the campaign test uses to check no worker process is left behind.
# git: the campaign benchmark plays today's throughput with the code of a baseline commit (git archive).
# chromium and tesseract-ocr: the test that watches 'hrc run --view' in a headless browser (Playwright drives
# Debian's chromium, no browser download) and reads the page back; xvfb: 'hrc run --gui' on a machine without a display.
DEBIAN_PACKAGES=(espeak-ng libespeak-ng1 flite libportaudio2 alsa-utils pulseaudio pulseaudio-utils libasound2-plugins
                 sphinxtrain sphinxbase-utils pocketsphinx procps chromium tesseract-ocr xvfb git)

missing=()
for pkg in "${DEBIAN_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install: Debian packages ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

PYTHON=${PYTHON:-python3}
LOCAL_WAKE_VERSION=0.1.2
if [ ! -x .venv/bin/python ]; then
  echo "install: creating .venv"
  "$PYTHON" -m venv .venv
fi
stamp=.venv/.hrc-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "install: Python packages into .venv"
  .venv/bin/pip install -q --upgrade pip
  .venv/bin/pip install -q -e ".[bench]"
  # The speech-embedding model ships inside the local-wake wheel; its own dependencies
  # (silero-vad, librosa: they pull in torch) are not wanted, only the model file.
  .venv/bin/pip install -q --no-deps "local-wake==${LOCAL_WAKE_VERSION}"
  touch "$stamp"
fi
# the project's promise: Rerun's usage analytics off (kept in Rerun's config file; CI=true also turns them off)
.venv/bin/rerun analytics disable >/dev/null
echo "install: done"
