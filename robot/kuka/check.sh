#!/usr/bin/env bash
# Compile the robot application with javac against the stand-ins in standins/ (not KUKA's
# API: the least of the Sunrise classes it uses), so that a typo or a wrong type is caught
# without Sunrise Workbench. Used by .ci/run.
set -euo pipefail
cd "$(dirname "$0")"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
javac -Xlint:all -Werror -encoding UTF-8 -d "$out" -sourcepath standins \
  $(find src -name '*.java')
test -f "$out/eda/kuka/EdaFriApplication.class"
echo "robot/kuka: EdaFriApplication compiles against the stand-ins"
