#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the box's Debian packages, one per architecture, from the box presets
# (box-amd64, aarch64, armhf: box-side components only), and checks them:
#   toolchain/package.sh                   amd64 + arm64 + armhf .debs in build/packages/
#   toolchain/package.sh --arch amd64      only the listed ones (amd64,arm64,armhf)
#   toolchain/package.sh --check           + the unit checks (systemd-analyze verify and
#                                          security <= 2.0) and the install test: a clean
#                                          Debian 12 chroot (mmdebstrap, the machine's apt
#                                          sources) installs the amd64 .deb with apt; the
#                                          installed binary refuses to start without a model,
#                                          installs a signed model with its own tools, runs
#                                          the installed config on the replay board
#                                          (tests/data/replay/jj4), then a model update
#   --no-deps                              skip apt (toolchain/setup-deps.sh)
# Exits non-zero naming the step that failed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

archs="amd64 arm64 armhf"
check=0
deps=1
while [ $# -gt 0 ]; do
	case "$1" in
	--arch) archs=$(echo "${2:?--arch: expected amd64,arm64,armhf}" | tr ',' ' '); shift ;;
	--check) check=1 ;;
	--no-deps) deps=0 ;;
	-h | --help) sed -n '3,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
	*) echo "package.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
	esac
	shift
done

preset_of() {
	case "$1" in
	amd64) echo box-amd64 ;;
	arm64) echo aarch64 ;;
	armhf) echo armhf ;;
	*) echo "package.sh: --arch: expected amd64, arm64 or armhf, got '$1'" >&2; exit 2 ;;
	esac
}

if [ "$deps" = 1 ]; then
	want=(host)
	for a in $archs; do
		case "$a" in arm64) want+=(aarch64) ;; armhf) want+=(armhf) ;; esac
	done
	"$root/toolchain/setup-deps.sh" "${want[@]}" package
fi

out=$root/build/packages
mkdir -p "$out"
for a in $archs; do
	p=$(preset_of "$a")
	echo "== $a: cmake --preset $p && cmake --build build/$p && cpack"
	cmake --preset "$p" >"$out/$a.configure.log" 2>&1 || { cat "$out/$a.configure.log"; echo "package.sh: $a: configure failed" >&2; exit 1; }
	cmake --build "build/$p" -j2 --target pirouette >"$out/$a.build.log" 2>&1 ||
		{ tail -n 30 "$out/$a.build.log"; echo "package.sh: $a: build failed (log: $out/$a.build.log)" >&2; exit 1; }
	(cd "build/$p" && cpack -G DEB >"$out/$a.cpack.log" 2>&1) ||
		{ cat "$out/$a.cpack.log"; echo "package.sh: $a: cpack failed" >&2; exit 1; }
	deb=$(ls "build/$p"/package/pirouette_*_"$a".deb)
	cp "$deb" "$out/"
	echo "   $out/$(basename "$deb") ($(du -k "$deb" | cut -f1) KiB)"
	dpkg-deb -f "$deb" Depends | sed 's/^/   Depends: /'
done

[ "$check" = 1 ] || exit 0

echo "== unit: systemd-analyze verify + security (exposure <= 2.0)"
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
dpkg-deb -x "$out"/pirouette_*_amd64.deb "$stage/root"
unit=$stage/root/usr/lib/systemd/system/pirouette.service
# verify resolves ExecStart= on this machine: point it at the unpacked binary.
sed "s|/usr/bin/pirouette|$stage/root/usr/bin/pirouette|" "$unit" >"$stage/pirouette.service"
systemd-analyze verify "$stage/pirouette.service" || { echo "package.sh: systemd-analyze verify failed" >&2; exit 1; }
systemd-analyze security --offline=yes --threshold=20 "$unit" | tail -n 1
systemd-analyze security --offline=yes --threshold=20 "$unit" >/dev/null ||
	{ echo "package.sh: systemd-analyze security: exposure above 2.0" >&2; exit 1; }

echo "== install test: mmdebstrap bookworm + apt install of the amd64 .deb"
sources=/etc/apt/sources.list.d/debian.sources
[ -r "$sources" ] || sources=/etc/apt/sources.list
deb=$(ls "$out"/pirouette_*_amd64.deb)
chroot_dir=$stage/chroot
# The checks run inside the chroot, as root and as the service user, against
# the installed files only.
cat >"$stage/check.sh" <<'CHECK'
set -eu
fail() { echo "install test: $*" >&2; exit 1; }
command -v pirouette >/dev/null || fail "no pirouette on PATH"
pirouette --version
getent passwd pirouette >/dev/null || fail "no pirouette user"
[ "$(stat -c %U:%G /var/lib/pirouette/slots)" = pirouette:pirouette ] || fail "/var/lib/pirouette/slots not the service's"
for f in /etc/pirouette/firmware.yaml /etc/pirouette/rig.yaml /usr/lib/systemd/system/pirouette.service \
	/usr/lib/udev/rules.d/60-pirouette.rules /usr/lib/systemd/network/80-pirouette-can.network; do
	[ -f "$f" ] || fail "missing $f"
done
grep -q '^BitRate=500000$' /usr/lib/systemd/network/80-pirouette-can.network || fail "can0 bitrate is not the DBC's"
grep -q '^/etc/pirouette/firmware.yaml$' /var/lib/dpkg/info/pirouette.conffiles || fail "firmware.yaml is not a conffile"
# The installed config, as the service runs it: without a model in the slots it
# must refuse with a message naming what is missing, not crash.
set +e
msg=$(runuser -u pirouette -- pirouette firmware --config /etc/pirouette/firmware.yaml --frames 1 2>&1)
rc=$?
set -e
echo "$msg" | sed 's/^/   firmware: /'
[ "$rc" -ne 0 ] || fail "firmware ran without cameras, trigger or model"
[ "$rc" -lt 128 ] || fail "firmware died of a signal ($rc)"

# docs/deployment.md steps 2, 4 and 7 with the package's own tools: a site key,
# a signed model installed into a slot on trial, the rig, then the installed
# config run by the service user on the replay board (the recording of
# tests/data/replay/jj4: 40 frame sets, 4 cameras), CAN into a candump log
# (the chroot has no can0; everything else as installed).
slots="--slot-a /var/lib/pirouette/slots/model.a --slot-b /var/lib/pirouette/slots/model.b"
cd /tmp
pirouette model keygen /tmp/site >/dev/null
install -m 0644 /tmp/site.pub /etc/pirouette/model.pub
cp /tmp/jj13.pmdl /tmp/model.bin
pirouette model sign /tmp/model.bin --key /tmp/site.key >/dev/null
pirouette model install /tmp/model.bin $slots --pubkey /etc/pirouette/model.pub | sed 's/^/   install: /'
chown pirouette: /var/lib/pirouette/slots/model.*
install -m 0644 /tmp/jj4/rig.yaml /etc/pirouette/rig.yaml
sed -e 's/^    mode: socketcan$/    mode: candump/' \
	-e 's|^    interface: can0$|&\n    log_path: "/tmp/poses.candump"|' /etc/pirouette/firmware.yaml >/tmp/firmware.yaml
grep -q 'log_path: "/tmp/poses.candump"' /tmp/firmware.yaml || fail "could not point the CAN output at a candump log"
run() { # $1: what the report must say about the model
	rm -f /tmp/poses.candump
	set +e
	report=$(runuser -u pirouette -- pirouette firmware --config /tmp/firmware.yaml --board replay \
		--recording /tmp/jj4 --frames 40 2>/tmp/firmware.log)
	rc=$?
	set -e
	echo "$report" | sed 's/^/   firmware: /'
	[ "$rc" -eq 0 ] || { cat /tmp/firmware.log >&2; fail "firmware on the replay board exited $rc"; }
	echo "$report" | grep -q "^frames 40, poses 40 " || fail "not 40 poses"
	echo "$report" | grep -q "$1" || fail "the report does not say '$1'"
	# 40 poses of 26 frames (PIR_POSE_HEADER 0x300 .. 0x32E) and the 1 Hz status.
	[ "$(grep -c ' 300#' /tmp/poses.candump)" -eq 40 ] || fail "not 40 pose headers on CAN"
	[ "$(grep -c ' 3[0-2][0-9A-F]#' /tmp/poses.candump)" -eq 1040 ] || fail "not 40 x 26 pose frames on CAN"
	grep -q ' 340#' /tmp/poses.candump || fail "no PIR_STATUS frame"
}
run "(signature ok), slot A"
[ "$(cat /var/lib/pirouette/slots/model.a.trial)" = installed ] || fail "slot A is not back on trial after a short run"
# Update (step 7): a newer signed image goes into slot B on trial and is the
# one the next start runs.
sleep 1 # a newer creation time than the first image
pirouette model example /tmp/update.bin --key /tmp/site.key >/dev/null
pirouette model install /tmp/update.bin $slots --pubkey /etc/pirouette/model.pub | sed 's/^/   install: /'
chown pirouette: /var/lib/pirouette/slots/model.*
run "(signature ok), slot B"
pirouette model slots $slots --pubkey /etc/pirouette/model.pub | sed 's/^/   slots: /'
echo "install test: ok"
CHECK
cp "$deb" "$stage/pirouette.deb"
mmdebstrap --variant=minbase \
	--customize-hook="copy-in $stage/check.sh $stage/pirouette.deb $root/tests/data/replay/jj13.pmdl $root/tests/data/replay/jj4 /tmp" \
	--customize-hook='chroot "$1" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends /tmp/pirouette.deb' \
	--customize-hook='chroot "$1" sh /tmp/check.sh' \
	bookworm "$chroot_dir" "$sources" >"$out/install-test.log" 2>&1 ||
	{ tail -n 40 "$out/install-test.log"; echo "package.sh: install test failed (log: $out/install-test.log)" >&2; exit 1; }
grep -E "install test|firmware:|install:|slots:|pirouette [0-9]" "$out/install-test.log" || true
echo "package.sh: ok"
