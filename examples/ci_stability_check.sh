#!/usr/bin/env bash
# A CI step for a project that builds on omni_analysis: certify the robot's stability.
# The step fails (exit 1) unless every LMI check is verified with a certified decay rate of
# at least 4 1/s; bad parameters exit 2. The JSON keeps the numbers as a CI artifact.
set -euo pipefail
params=()
if [ -n "${ROBOT_PARAMS:-}" ]; then params=(--params "$ROBOT_PARAMS"); fi
omni-analysis lmi "${params[@]}" --min-decay-rate 4 --json stability.json
