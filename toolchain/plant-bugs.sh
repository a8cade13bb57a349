#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Plants each deliberate bug of docs/ci.md "Planted bugs the suite catches" in
# a copy of the tree (the checkout is not touched), builds the test that
# should catch it (host-release), runs it, and prints one line per bug:
# CAUGHT (the test failed) or MISSED (it passed). Exit 1 if any was missed.
#
#   toolchain/plant-bugs.sh [--keep DIR] [BUG...]     (default: every bug)
#
# The copy is built in DIR/build/host-release (a temporary directory unless
# --keep); through ccache only the planted files and what includes them
# compile. Bugs: kl_position kl_colour resample_fixed rng_seed section_crc
# vlmm_empty.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
keep=""
if [[ ${1:-} == --keep ]]; then
	keep=$2
	shift 2
fi
work=${keep:-$(mktemp -d /tmp/pirouette-plant.XXXXXX)}
mkdir -p "$work"
[[ -n $keep ]] || trap 'rm -rf "$work"' EXIT

# bug -> file | test target | test binary (under build/host-release) | text | planted text
table() {
	python3 - "$@" <<'PY'
import json, sys
bugs = {
 "kl_position": ["tracker/core/src/blob_scorer.cpp", "core_blob_scorer_test", "tests/tracker/core/core_blob_scorer_test",
   "float kl = gaussianKl<3>(mf, cf, shapeLogDet_[i], g.mean[i], g.covInv[i], g.logDet[i]);",
   "const Eigen::Matrix3f cfInv = cf.inverse(); float kl = gaussianKl<3>(g.mean[i], g.cov[i], g.logDet[i], mf, cfInv, shapeLogDet_[i]);"],
 "kl_colour": ["tracker/core/src/blob_scorer.cpp", "core_blob_scorer_test", "tests/tracker/core/core_blob_scorer_test",
   "isotropicKl<3>(colourF, s.colourVar, g.colour[i], g.colourVar[i])",
   "isotropicKl<3>(g.colour[i], g.colourVar[i], colourF, s.colourVar)"],
 "resample_fixed": ["tracker/core/include/pirouette/core/resample.h", "core_resample_test", "tests/tracker/core/core_resample_test",
   "float u = rng.uniform() * step;", "float u = 0.5f * step; (void)rng;"],
 "rng_seed": ["tracker/core/include/pirouette/core/rng.h", "core_rng_test", "tests/tracker/core/core_rng_test",
   "z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;", "z = (z ^ (z >> 28)) * 0x94d049bb133111ebull;"],
 "section_crc": ["image/src/verify.cpp", "image_container_test", "tests/image/image_container_test",
   "if (scrc != e.crc32c)", "if (false && scrc != e.crc32c)"],
 "vlmm_empty": ["tracker/learn/src/vlmm.cpp", "learn_vlmm_test", "tests/tracker/learn/learn_vlmm_test",
   "\tif (!(n > 0))\n\t\tthrow std::invalid_argument(\"VLMM log-loss: no symbols to score\");",
   "\tif (!(n > 0))\n\t\treturn 0.0;"],
}
cmd, *args = sys.argv[1:]
if cmd == "names":
    print(" ".join(bugs))
elif cmd == "field":
    print(bugs[args[0]][int(args[1])])
elif cmd == "plant":
    f, _, _, a, b = bugs[args[0]]
    path = args[1] + "/" + f
    s = open(path).read()
    if s.count(a) != 1:
        sys.exit("plant-bugs: the text to change in %s is not there once (the code moved: update the table)" % f)
    open(path, "w").write(s.replace(a, b))
PY
}

bugs=("$@")
[[ ${#bugs[@]} -gt 0 ]] || read -r -a bugs <<<"$(table names)"

# The copy: tracked and untracked-but-not-ignored files, as in the working tree.
(cd "$root" && { git ls-files; git ls-files --others --exclude-standard; } | sort -u | tar -cf - -T -) |
	tar -xf - -C "$work"
(cd "$work" && cmake --preset host-release >"$work/configure.log")

missed=0
for bug in "${bugs[@]}"; do
	file=$(table field "$bug" 0)
	target=$(table field "$bug" 1)
	bin=$(table field "$bug" 2)
	cp "$work/$file" "$work/$file.orig"
	table plant "$bug" "$work"
	if ! (cd "$work" && cmake --build build/host-release -j2 --target "$target" >"$work/$bug.build.log" 2>&1); then
		echo "$bug: BUILD FAILED ($work/$bug.build.log)"
		missed=1
	elif (cd "$work/build/host-release" && "./$bin" >"$work/$bug.test.log" 2>&1); then
		echo "$bug: MISSED ($target passed with $file planted)"
		missed=1
	else
		echo "$bug: CAUGHT by $target: $(grep -E '^\[  FAILED  \] [A-Za-z]' "$work/$bug.test.log" |
			grep -v ' ms)' | sed 's/\[  FAILED  \] //' | sort -u | paste -sd' ')"
	fi
	mv "$work/$file.orig" "$work/$file"
done
exit $missed
