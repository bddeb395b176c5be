#!/bin/sh
# check-layout.sh -- the source tree's rules, checked by `make test`:
#  1. src/ folders form one order (the data flow): a file includes headers of
#     its own folder and of folders before it, never of a later one;
#  2. tools/ and examples/ are clients of the public header: they include
#     only srstream.h, system headers and their own folder's headers;
#  3. README.md's layout table names every source file of src/ in the row
#     of its folder.
# Prints each violation and "N passed, N failed"; exits non-zero on any.
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top" || exit 1
ORDER="core mesh io container stencil pass convert fit coder measure remesh api"
rank() { i=0; for s in $ORDER; do [ "$s" = "$1" ] && { echo $i; return; }; i=$((i + 1)); done; echo -1; }
P=0; F=0
bad() { echo "FAIL $*"; F=$((F + 1)); }
for d in src/*/; do
    d=${d%/}; s=${d#src/}
    if [ "$(rank "$s")" = -1 ]; then bad "$d: folder not in the layout order ($ORDER)"; continue; fi
done
for f in src/*/*.c src/*/*.h; do
    s=$(echo "$f" | cut -d/ -f2); rs=$(rank "$s"); ok=1
    for h in $(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$f"); do
        case "$h" in
            srstream.h) continue ;;
            */*) hs=${h%%/*} ;;
            *) bad "$f: includes \"$h\" without its folder"; ok=0; continue ;;
        esac
        rh=$(rank "$hs")
        if [ "$rh" = -1 ] || [ ! -f "src/$h" ]; then bad "$f: includes \"$h\", not a header of src/"; ok=0
        elif [ "$rh" -gt "$rs" ]; then bad "$f: includes \"$h\" ($hs comes after $s)"; ok=0; fi
    done
    [ $ok = 1 ] && P=$((P + 1))
done
for f in tools/*.c tools/*.h examples/*.c; do
    [ -f "$f" ] || continue
    dir=$(dirname "$f"); ok=1
    for h in $(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$f"); do
        [ "$h" = srstream.h ] && continue
        [ -f "$dir/$h" ] && case "$h" in */*) ;; *) continue ;; esac
        bad "$f: includes \"$h\" (a client of srstream.h includes no internal header)"; ok=0
    done
    [ $ok = 1 ] && P=$((P + 1))
done
layout=$(sed -n '/^## Layout of the source/,/^## /p' README.md)
for f in src/*/*.c; do
    d=$(dirname "$f"); b=$(basename "$f")
    if echo "$layout" | grep "^| \`$d/\`" | grep -q "\`$b\`"; then P=$((P + 1))
    else bad "README.md: the layout row of $d/ does not name $b"; fi
done
echo "$P passed, $F failed"
[ "$F" = 0 ]
