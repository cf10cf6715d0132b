#!/usr/bin/env bash
# Makes (or reuses) a sysroot of Debian 12's own packages for an ARM board, to cross-build and
# run gst-laser3d under qemu-user:
#
#   cross/sysroot.sh arm64|armhf        prints the sysroot's path on its last line
#
# - the package list is cross/sysroot-packages.txt; apt resolves its dependency closure for the
#   target architecture from an empty system (Depends + Pre-Depends, no Recommends), with a
#   private apt state (lists, archives, an empty dpkg status) under the cache folder: the host's
#   dpkg database and architectures are not touched, and nothing is installed;
# - the .debs are downloaded from the host's Debian sources (/etc/apt/sources.list*) and
#   unpacked with `dpkg -x` (no maintainer scripts run);
# - fix-ups: /bin, /sbin, /lib merged into /usr as on an installed Debian 12 (usrmerge);
#   absolute symlinks made relative so that they resolve inside the sysroot; the BLAS / LAPACK
#   alternatives linked (no maintainer scripts run); opencv4.pc's Libs
#   trimmed to the OpenCV modules unpacked. The .pc files keep prefix=/usr: the meson cross files
#   set sys_root (PKG_CONFIG_SYSROOT_DIR) and pkg_config_libdir (PKG_CONFIG_LIBDIR) instead.
#
# Cache: ${LASER3D_SYSROOT_CACHE:-/var/cache/gst-laser3d}/sysroot-<arch>, reused when its key
# (a hash of the package list, this script and the architecture) matches; anything else rebuilds
# it (into a temporary folder renamed at the end, so an interrupted run leaves no half sysroot).
# The downloaded .debs stay in <cache>/apt-<arch>/archives, so a rebuild downloads only what
# changed. The sysroot is outside the git tree; CI reuses it when it exists.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
arch=${1:?usage: cross/sysroot.sh arm64|armhf}
case "$arch" in
  arm64) triplet=aarch64-linux-gnu ;;
  armhf) triplet=arm-linux-gnueabihf ;;
  *) echo "cross/sysroot.sh: unknown architecture '$arch' (arm64 or armhf)" >&2; exit 2 ;;
esac
list="$here/sysroot-packages.txt"
cache=${LASER3D_SYSROOT_CACHE:-/var/cache/gst-laser3d}
root="$cache/sysroot-$arch"
key="$(cat "$list" "$0" | sha256sum | cut -c1-16)-$arch"
log() { echo ">> sysroot-$arch: $*" >&2; }

if [ -f "$root/.laser3d-sysroot-key" ] && [ "$(cat "$root/.laser3d-sysroot-key")" = "$key" ]; then
  log "cached ($root, key $key)"
  echo "$root"
  exit 0
fi

mkdir -p "$cache" || { echo "cross/sysroot.sh: cannot create $cache (set LASER3D_SYSROOT_CACHE)" >&2; exit 1; }
state="$cache/apt-$arch"
mkdir -p "$state/lists/partial" "$state/archives/partial"
: > "$state/status" # an empty system: apt resolves the whole closure
APT=(apt-get -q
  -o "APT::Architecture=$arch" -o "APT::Architectures::=$arch"
  -o "Dir::State::Lists=$state/lists" -o "Dir::State::status=$state/status"
  -o "Dir::Cache::archives=$state/archives"
  -o "Dir::Cache::pkgcache=" -o "Dir::Cache::srcpkgcache="
  -o "APT::Install-Recommends=false" -o "APT::Install-Suggests=false"
  -o "APT::Sandbox::User=root")

with_deps=() alone=()
while read -r name flag; do
  case "$name" in ''|'#'*) continue ;; esac
  if [ "${flag:-}" = nodeps ]; then alone+=("$name"); else with_deps+=("$name"); fi
done < "$list"

log "apt-get update (the $arch package lists of the host's Debian sources)"
"${APT[@]}" update >&2
# The closure as apt would install it ("Inst NAME (VERSION SUITES [ARCH])...", then the packages
# taken alone (their candidate version); the archive file names apt gives them (epoch ':' -> %3a).
resolved=$( { "${APT[@]}" -s install "${with_deps[@]}" | sed -n 's/^Inst \([^ ]*\) (\([^ ]*\) [^[]*\[\([^]]*\)\]).*/\1 \2 \3/p'
              [ ${#alone[@]} -eq 0 ] || "${APT[@]/#apt-get/apt-cache}" show --no-all-versions "${alone[@]}" |
                awk '/^Package:/{p=$2} /^Version:/{v=$2} /^Architecture:/{print p, v, $2}'; } | sort -u)
mapfile -t debs < <(awk '{ v = $2; sub(/:/, "%3a", v); print $1 "_" v "_" $3 ".deb" }' <<< "$resolved")
log "${#debs[@]} packages: downloading what $state/archives does not hold yet"
"${APT[@]}" -y -d install "${with_deps[@]}" >&2
if [ ${#alone[@]} -gt 0 ]; then
  (cd "$state/archives" && "${APT[@]}" download "${alone[@]}" >&2)
fi
for f in "${debs[@]}"; do
  [ -f "$state/archives/$f" ] || { echo "cross/sysroot.sh: $f was not downloaded" >&2; exit 1; }
done
# .debs of earlier package lists that this one does not use
declare -A wanted=()
for f in "${debs[@]}"; do wanted[$f]=1; done
for f in "$state/archives"/*.deb; do
  [ -e "$f" ] && [ -z "${wanted[$(basename "$f")]:-}" ] && rm -f "$f"
done

new="$root.new"
rm -rf "$new" "$root.old"
mkdir -p "$new"
log "unpacking ${#debs[@]} packages into $new (dpkg -x)"
printf '%s\n' "${debs[@]}" | (cd "$state/archives" && xargs -P 2 -I{} dpkg -x {} "$new")

# usrmerge, as on an installed Debian 12 (the packages still ship /lib, /bin, /sbin)
for d in bin sbin lib; do
  if [ -d "$new/$d" ] && [ ! -L "$new/$d" ]; then
    mkdir -p "$new/usr/$d"
    cp -a "$new/$d/." "$new/usr/$d/"
    rm -rf "${new:?}/$d"
    ln -s "usr/$d" "$new/$d"
  fi
done
# Absolute symlinks (/usr/lib/<triplet>/libz.so -> /lib/<triplet>/libz.so.1.2.13) would point
# into the host: make them relative, resolved inside the sysroot.
fixed=0
while IFS= read -r -d '' link; do
  target=$(readlink "$link")
  ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$new$target")" "$link"
  fixed=$((fixed + 1))
done < <(find "$new" -type l -lname '/*' -print0)
log "$fixed absolute symlinks made relative"
# Libraries Debian installs through update-alternatives (a maintainer script dpkg -x does not
# run): the reference BLAS / LAPACK that OpenCV links, usr/lib/<triplet>/{blas,lapack}/lib*.so.3,
# are linked from usr/lib/<triplet> as the alternatives would.
for d in blas lapack; do
  for f in "$new/usr/lib/$triplet/$d"/lib*.so*; do
    [ -e "$f" ] || continue
    [ -e "$new/usr/lib/$triplet/$(basename "$f")" ] || ln -s "$d/$(basename "$f")" "$new/usr/lib/$triplet/$(basename "$f")"
  done
done
# opencv4.pc lists every OpenCV module; keep those whose library is in the sysroot.
pc="$new/usr/lib/$triplet/pkgconfig/opencv4.pc"
if [ -f "$pc" ]; then
  libs=""
  for l in $(sed -n 's/^Libs: *//p' "$pc"); do
    case "$l" in
      -lopencv_*) [ -e "$new/usr/lib/$triplet/lib${l#-l}.so" ] && libs+=" $l" ;;
      *) libs+=" $l" ;;
    esac
  done
  sed -i "s|^Libs: .*|Libs:$libs|" "$pc"
  log "opencv4.pc Libs:$libs"
fi
# sanity: what the build and the runs need is there
for f in "usr/lib/$triplet/pkgconfig/gstreamer-1.0.pc" "usr/lib/$triplet/libc.so.6" \
         "usr/bin/gst-launch-1.0" "usr/lib/$triplet/gstreamer-1.0/libgstcoreelements.so" \
         "usr/include/eigen3/Eigen/Core" "usr/lib/$triplet/libgtest.a"; do
  [ -e "$new/$f" ] || { echo "cross/sysroot.sh: $f missing from the sysroot" >&2; exit 1; }
done

echo "$resolved" > "$new/.laser3d-sysroot-packages" # NAME VERSION ARCH
echo "$key" > "$new/.laser3d-sysroot-key"
[ ! -e "$root" ] || mv "$root" "$root.old"
mv "$new" "$root"
rm -rf "$root.old"
log "ready: $root ($(du -sh "$root" | cut -f1), key $key)"
echo "$root"
