#!/usr/bin/env bash
# Fetches the Stanford bunny from the npm registry (package `bunny`, which ships it as JavaScript arrays) and writes it
# as a Wavefront OBJ in its own units (about 10 units tall, y up): DEST/bunny.obj. Idempotent: does nothing when the
# file exists. Needs node and npm (scripts/setup.sh installs Debian's when they are missing).
set -euo pipefail
dest=${1:?usage: fetch_bunny.sh DEST_FOLDER}
version=1.0.1
if [[ -s "$dest/bunny.obj" ]]; then
  echo "setup: bunny model already in $dest"
  exit 0
fi
mkdir -p "$dest"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && npm pack "bunny@$version" --silent >/dev/null)
tar -xzf "$work/bunny-$version.tgz" -C "$work"
node -e '
const bunny = require(process.argv[1]);
const lines = ["# Stanford bunny, npm package bunny@" + process.argv[3] + " (Stanford 3D Scanning Repository)"];
for (const p of bunny.positions) lines.push("v " + p.join(" "));
for (const c of bunny.cells) lines.push("f " + c.map((i) => i + 1).join(" "));
require("fs").writeFileSync(process.argv[2], lines.join("\n") + "\n");
' "$work/package/index.js" "$dest/bunny.obj.partial" "$version"
mv "$dest/bunny.obj.partial" "$dest/bunny.obj"
echo "setup: wrote $dest/bunny.obj"
