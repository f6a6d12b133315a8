#!/usr/bin/env bash
# Rebuild three.min.js: three.js 0.188.0 from npm (MIT, LICENSE beside this file), only the
# classes entry.js names, bundled by esbuild 0.24.2 into one minified script that defines the
# global THREE. The report inlines it: nothing is fetched when a report is viewed.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
npm pack --silent three@0.188.0 >/dev/null
tar xzf three-0.188.0.tgz
npm install --no-save --silent esbuild@0.24.2 >/dev/null
cp "$here/entry.js" .
node_modules/.bin/esbuild entry.js --bundle --minify --format=iife --global-name=THREE \
  --outfile="$here/three.min.js"
cp package/LICENSE "$here/LICENSE"
