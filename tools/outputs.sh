#!/bin/sh
# outputs.sh SRSTREAM DATA OUTDIR -- runs every command on the shared meshes
# (DATA: ../shared/data) and on generated meshes and keeps every output
# (files, stdout, stderr, exit code) in OUTDIR. Refactors that must not
# change a byte compare two builds with `diff -r OUT_A OUT_B`; lines that
# report time or peak RSS are dropped (they differ from run to run).
set -u
S=$1; D=$2; O=$3
mkdir -p "$O"; cd "$O" || exit 1
n=0
run() { # run NAME ARGS...: stdout, stderr and status of one command
    name=$1; shift
    "$S" "$@" >"$name.out" 2>"$name.err"; echo $? >"$name.rc"
    sed -i -E '/[0-9.]+ s, peak RSS|"seconds":|peak_rss|"run":|[0-9.]+ s\b.*MiB/d' "$name.out" "$name.err"
}
run gen-octa6 -f gen --levels 6 -o octa.srm
run gen-torus -f gen --base torus --levels 5 --f32 -o torus.srm
run gen-disk -f gen --base disk --levels 5 --zstd -o disk.srm
run gen-bip -f gen --base bipyramid:7 --levels 5 --refine butterfly --detail -o bip.srm
run gen-ico-json -f gen --base icosahedron --levels 4 --refine butterfly -o ico.srm --json
for m in bunny-disk3.obj bunny-octa6.off torusknot4.off; do
  b=${m%.*}
  run imp-$b -f import "$D/$m" -o $b.srm
  run imp-$b-l2 -f import "$D/$m" --levels 2 --f32 --zstd=5 -o $b-l2.srm --json
done
run exp0 -f export bunny-disk3.srm --level 0 -o base0.obj
run gen-filebase -f gen --base ./base0.obj --levels 3 --refine butterfly -o fb.srm
for b in octa torus disk bip ico bunny-disk3 bunny-octa6 torusknot4 bunny-disk3-l2 fb; do
  run info-$b info $b.srm
  run infov-$b info $b.srm --verify --json
  run exp-$b -f export $b.srm -o $b-exp.obj
  run expl1-$b -f export $b.srm --level 1 -o $b-l1.off
  run expply-$b -f export $b.srm -o $b-exp.ply --binary
  run expaply-$b -f export $b.srm --level 2 -o $b-a.ply
  run fwd-$b -f forward $b.srm -o $b.srw -T 2
  run fwdo-$b -f forward $b.srm --scheme optimized -o $b-o.srw --json
  run infow-$b info $b-o.srw --json
  run inv-$b -f inverse $b.srw -o $b-inv.srm
  run invo-$b -f inverse $b-o.srw -o $b-invo.srm --f32
  run dump-$b dump $b-o.srw
  run ana-$b analyze $b.srm
  run anaj-$b analyze $b.srm --json --bits 10 -T 2
  run enc-$b -f encode $b.srm -o $b.srz
  run enco-$b -f encode $b.srm --scheme optimized --rate 4 -o $b-o.srz --json
  run encb-$b -f encode $b-o.srw --bytes 60000 -o $b-b.srz
  run dec-$b -f decode $b.srz -o $b-dec.srm
  run decp-$b -f decode $b-o.srz --bytes 6000 -o $b-decp.obj
  run decl-$b -f decode $b.srz --level 1 -o $b-decl.ply --json
  run dist-$b dist $b.srm $b-dec.srm
  run distj-$b dist $b.srm $b-decp.obj --json -T 1
done
for m in bunny-disk3.obj bunny-octa6.off; do
  run expo-${m%.*} -f export ${m%.*}.srm --order original -o ${m%.*}-orig.obj
done
run rd-octa rd octa.srm --rates 0.5,2,6 --samples 20000
run rdj-disk3 rd bunny-disk3.srm --rates 1,4 --json --scheme optimized --samples 20000
run rdc-octa6 rd bunny-octa6.srm --rates 2,8 --csv rd.csv --svg rd.svg --samples 20000
run err-1 import octa.srm -o x.srm
run err-2 info $D/bunny-octa6.off
run err-3 decode octa.srm -o y.srm
run err-4 forward octa.srw -o y.srw
run err-5 bogus
rm -f *.tmp-*
