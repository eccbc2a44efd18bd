#!/usr/bin/env bash
# Installs torchrl-rlingua and everything it needs on a fresh machine (CPU only), in ~2-4 minutes.
# Use it inside a virtual environment with Python >= 3.11:
#   python3.11 -m venv .venv && . .venv/bin/activate && bash scripts/install.sh
# The optional local LLM server (llama.cpp, ~14 minutes of compiling) is a separate step:
#   bash scripts/install_local_llm.sh
set -euo pipefail
cd "$(dirname "$0")/.."
python - <<'PY'
import sys
if sys.version_info < (3, 11):
    sys.exit(f"torchrl-rlingua needs Python >= 3.11 (this is {sys.version.split()[0]})")
PY
# torch first, pinned: an unpinned torch pulls a multi-GB CUDA build.
python -m pip install --quiet "torch==2.13.0"
python -m pip install --quiet -e ".[test,distributed]"
