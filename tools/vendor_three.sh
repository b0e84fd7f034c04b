#!/usr/bin/env bash
# Refresh python/kinemath/vendor/three/ from the npm package `three`.
#
#   tools/vendor_three.sh [THREE_VERSION]     (default: the version in VERSION)
#
# The npm package ships its ES module build unminified and split in two files
# (three.module.js importing three.core.js), so the module build is minified into one
# ES module with esbuild (pinned below), and OrbitControls likewise, keeping its
# `import ... from "three"`, which the viewer page resolves with an import map.
# Needs node and npm; works in a temporary directory and leaves nothing else behind.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$here/python/kinemath/vendor/three"
version="${1:-$(cat "$dest/VERSION" 2>/dev/null || echo 0.187.0)}"
esbuild_version="0.28.2"

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
npm pack --silent "three@$version" >/dev/null
tar xzf "three-$version.tgz"
npm init -y >/dev/null
npm install --silent --no-audit --no-fund --no-save "esbuild@$esbuild_version" >/dev/null
esbuild=node_modules/.bin/esbuild

mkdir -p "$dest"
"$esbuild" package/build/three.module.js --bundle --minify --format=esm --legal-comments=none \
  --log-level=warning --outfile="$dest/three.module.min.js"
"$esbuild" package/examples/jsm/controls/OrbitControls.js --minify --format=esm --legal-comments=none \
  --log-level=warning --outfile="$dest/OrbitControls.min.js"
cp package/LICENSE "$dest/LICENSE"
echo "$version" > "$dest/VERSION"
cat > "$dest/README.md" <<NOTE
# three.js $version (MIT, see LICENSE)

From the npm package \`three@$version\`: \`build/three.module.js\` (with the
\`build/three.core.js\` it imports) bundled and minified into \`three.module.min.js\`,
and \`examples/jsm/controls/OrbitControls.js\` minified into \`OrbitControls.min.js\`
(it imports from \`"three"\`), both with esbuild $esbuild_version. The code is
otherwise unchanged. Regenerate with \`make vendor-three\` (\`tools/vendor_three.sh\`).
NOTE
echo "vendored three $version into $dest: $(wc -c < "$dest/three.module.min.js") + $(wc -c < "$dest/OrbitControls.min.js") bytes"
