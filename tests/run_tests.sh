#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-2.0-only
# The project's test command (README, .ci/run). Runs pytest with the current
# `python` (activate the environment you installed tbbm into first); extra
# arguments go to pytest. "No tests collected" counts as a failure.
set -uo pipefail
cd "$(dirname "$0")/.."
python -m pytest -q tests "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "run_tests.sh: pytest collected no tests; treating as a failure" >&2
  exit 1
fi
exit "$rc"
