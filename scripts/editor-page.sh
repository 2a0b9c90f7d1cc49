#!/usr/bin/env bash
# Builds the editor's page (editor/dist) that `penumbra edit` serves: checks Node.js and npm,
# installs Debian's nodejs and npm only when `node` is absent (never the npm package over a
# Node.js that already provides npm), installs the page's dependencies from the lock file and
# builds it.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
if ! command -v node >/dev/null 2>&1; then
  echo "editor-page: installing Debian's nodejs and npm" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq nodejs npm >/dev/null
elif ! command -v npm >/dev/null 2>&1; then
  echo "editor-page: node $(node --version) is installed without npm; install the npm that belongs to it (Debian: apt-get install npm, for Debian's nodejs)" >&2
  exit 1
fi
node_version=$(node --version)
npm_version=$(npm --version)
major=${node_version#v}
major=${major%%.*}
if [ "$major" -lt 18 ]; then
  echo "editor-page: node $node_version is too old; the page's build tools (Vite 5) need Node.js 18 or newer" >&2
  exit 1
fi
echo "editor-page: node $node_version, npm $npm_version" >&2
cd editor
npm ci --no-audit --no-fund --loglevel=error
npm run build
