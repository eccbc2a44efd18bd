#!/usr/bin/env bash
# One command installs everything torchrl-rlingua needs on a fresh machine (CPU only).
set -euo pipefail
cd "$(dirname "$0")/.."
# torch first, pinned: an unpinned torch pulls a multi-GB CUDA build.
python -m pip install --quiet "torch==2.13.0"
python -m pip install --quiet -e ".[test]"
if [ -x scripts/install_local_llm.sh ] || [ -f scripts/install_local_llm.sh ]; then
  bash scripts/install_local_llm.sh
fi
