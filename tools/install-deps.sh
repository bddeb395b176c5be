#!/bin/sh
# install-deps.sh FILE:PACKAGE ... -- installs the Debian packages whose file is
# missing. As root it runs apt-get; otherwise it names them and fails.
missing=""
for pair in "$@"; do
    file=${pair%%:*}
    pkg=${pair#*:}
    [ -e "$file" ] || missing="$missing $pkg"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" != 0 ]; then
    echo "srstream: missing Debian packages:$missing" >&2
    echo "          install them with: sudo apt-get install$missing" >&2
    exit 1
fi
echo "srstream: installing Debian packages:$missing" >&2
export DEBIAN_FRONTEND=noninteractive
if ! apt-get install -y --no-install-recommends $missing >/dev/null 2>&1; then
    apt-get update >/dev/null 2>&1 || true
    apt-get install -y --no-install-recommends $missing >/dev/null || {
        echo "srstream: apt-get install$missing failed" >&2; exit 1; }
fi
