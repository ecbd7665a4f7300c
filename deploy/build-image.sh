#!/usr/bin/env bash
# Builds and tags filament:latest from the repository's Dockerfile on a
# machine with a Docker engine but no container registry (CI here).
#
#   deploy/build-image.sh            # base images if missing, then filament:latest
#   deploy/build-image.sh --bases    # only the base images (and filament-postgres)
#
# With a registry none of this is needed: `docker build -t filament .`.
#
# What it does, each step only when needed:
#  1. The base images the Dockerfile's FROM lines name, made locally under
#     those names: a Debian bookworm root filesystem from Debian's packages
#     (debootstrap, minbase, trimmed like the official slim image), imported
#     as debian:bookworm-slim; the same root filesystem with gcc, libc6-dev
#     and this machine's Rust toolchain (rustup and the default toolchain
#     from ~/.rustup, ~/.cargo) as rust:1-slim-bookworm. Also
#     filament-postgres:15 (deploy/postgres/Dockerfile, Debian's postgresql
#     package) for deploy/compose.yaml.
#  2. When a container cannot reach crates.io, `cargo vendor` into
#     deploy/offline/vendor and --build-arg FILAMENT_OFFLINE=1.
#  3. docker build -t filament:latest with --build-arg FILAMENT_GIT_COMMIT
#     (the build context has no .git), so `filament --version` names it.
#
# Environment: DEBIAN_MIRROR (default http://deb.debian.org/debian),
# FILAMENT_IMAGE_WORK (scratch directory, default target/image-build; the
# root filesystem is cached there as rootfs.tar), FILAMENT_OFFLINE=0|1 to
# force the choice of step 2.
set -euo pipefail
cd "$(dirname "$0")/.."

MIRROR=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
WORK=${FILAMENT_IMAGE_WORK:-$PWD/target/image-build}
SUITE=bookworm
mkdir -p "$WORK"

say() { echo "build-image: $*" >&2; }
have_image() { docker image inspect "$1" >/dev/null 2>&1; }
seconds() { date +%s; }

# The trimmed bookworm root filesystem, cached as $WORK/rootfs.tar.
rootfs_tar() {
  if [ -s "$WORK/rootfs.tar" ]; then return; fi
  if ! command -v debootstrap >/dev/null 2>&1; then
    say "debootstrap is missing: apt-get install debootstrap (needs root)"
    exit 1
  fi
  local t0 root="$WORK/rootfs"
  t0=$(seconds)
  rm -rf "$root"
  say "debootstrap $SUITE from $MIRROR (a few minutes)"
  debootstrap --variant=minbase "$SUITE" "$root" "$MIRROR" >"$WORK/debootstrap.log" 2>&1 \
    || { tail -20 "$WORK/debootstrap.log" >&2; exit 1; }
  # As the official slim image: no documentation, manuals or locales
  # installed from here on, none left now, no package lists or caches.
  cat >"$root/etc/dpkg/dpkg.cfg.d/docker" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
path-exclude /usr/share/locale/*
EOF
  cat >"$root/etc/apt/apt.conf.d/docker-clean" <<'EOF'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache ""; Dir::Cache::srcpkgcache "";
EOF
  echo 'APT::Install-Recommends "false";' >"$root/etc/apt/apt.conf.d/docker-no-recommends"
  printf 'deb %s %s main\ndeb %s %s-updates main\ndeb http://deb.debian.org/debian-security %s-security main\n' \
    "$MIRROR" "$SUITE" "$MIRROR" "$SUITE" "$SUITE" >"$root/etc/apt/sources.list"
  find "$root/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete 2>/dev/null || true
  rm -rf "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/usr/share/locale/* \
    "$root"/var/lib/apt/lists/* "$root"/var/cache/apt/* "$root"/var/log/* "$root"/tmp/*
  tar -C "$root" --numeric-owner -cf "$WORK/rootfs.tar.part" .
  mv "$WORK/rootfs.tar.part" "$WORK/rootfs.tar"
  rm -rf "$root"
  say "root filesystem: $(du -h "$WORK/rootfs.tar" | cut -f1) in $(($(seconds) - t0)) s"
}

make_debian() {
  have_image debian:bookworm-slim && return
  rootfs_tar
  docker import --change 'CMD ["bash"]' "$WORK/rootfs.tar" debian:bookworm-slim >/dev/null
  say "made debian:bookworm-slim"
}

# The Rust toolchain rustup runs here by default, as a directory name.
toolchain_dir() {
  local name
  name=$(rustup show active-toolchain 2>/dev/null | cut -d' ' -f1)
  [ -n "$name" ] || { say "no active rustup toolchain on this machine"; exit 1; }
  readlink -f "${RUSTUP_HOME:-$HOME/.rustup}/toolchains/$name"
}

make_rust() {
  have_image rust:1-slim-bookworm && return
  rootfs_tar
  local t0 root="$WORK/rust-rootfs" tc rustup_bin
  t0=$(seconds)
  tc=$(toolchain_dir)
  rustup_bin=$(command -v rustup)
  rm -rf "$root" && mkdir -p "$root"
  tar -C "$root" -xf "$WORK/rootfs.tar"
  # gcc and libc6-dev, as in the official image (crates that build C).
  cp /etc/resolv.conf "$root/etc/resolv.conf"
  chroot "$root" sh -c 'apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends gcc libc6-dev ca-certificates && rm -rf /var/lib/apt/lists/*' \
    >"$WORK/rust-apt.log" 2>&1 || { tail -20 "$WORK/rust-apt.log" >&2; say "apt-get in the rust root filesystem failed"; exit 1; }
  : >"$root/etc/resolv.conf"
  # This machine's toolchain under the official image's paths, without its
  # documentation or the standard library's sources.
  local name
  name=$(basename "$tc")
  mkdir -p "$root/usr/local/rustup/toolchains/$name" "$root/usr/local/cargo/bin"
  tar -C "$tc" --exclude=./share/doc --exclude=./lib/rustlib/src -cf - . \
    | tar -C "$root/usr/local/rustup/toolchains/$name" -xf -
  printf 'version = "12"\ndefault_toolchain = "%s"\nprofile = "minimal"\n' "$name" \
    >"$root/usr/local/rustup/settings.toml"
  cp "$(readlink -f "$rustup_bin")" "$root/usr/local/cargo/bin/rustup"
  for p in cargo rustc rustdoc cargo-clippy clippy-driver rustfmt cargo-fmt; do
    ln -sf rustup "$root/usr/local/cargo/bin/$p"
  done
  chmod -R a+rX "$root/usr/local/rustup" "$root/usr/local/cargo"
  tar -C "$root" --numeric-owner -cf - . | docker import \
    --change 'ENV RUSTUP_HOME=/usr/local/rustup' \
    --change 'ENV CARGO_HOME=/usr/local/cargo' \
    --change 'ENV PATH=/usr/local/cargo/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    --change 'CMD ["bash"]' - rust:1-slim-bookworm >/dev/null
  rm -rf "$root"
  say "made rust:1-slim-bookworm ($name) in $(($(seconds) - t0)) s"
}

make_postgres() {
  have_image filament-postgres:15 && return
  docker build --force-rm -q -t filament-postgres:15 deploy/postgres >"$WORK/postgres-build.log" 2>&1 \
    || { tail -20 "$WORK/postgres-build.log" >&2; exit 1; }
  say "made filament-postgres:15 (deploy/postgres)"
}

# Whether a build container reaches crates.io over HTTPS that it trusts
# (one search request by cargo, in the build image; a proxy that
# re-signs TLS with its own certificate fails it, as it would the build).
containers_reach_crates_io() {
  docker run --rm rust:1-slim-bookworm timeout 20 cargo search --limit 1 itoa \
    >/dev/null 2>&1
}

vendor() {
  local lock
  lock=$(sha256sum Cargo.lock | cut -d' ' -f1)
  if [ -f deploy/offline/config.toml ] && [ "$(cat deploy/offline/vendor/.cargo-lock-sha256 2>/dev/null)" = "$lock" ]; then
    say "a container cannot reach crates.io: deploy/offline/vendor is up to date with Cargo.lock"
    return
  fi
  say "a container cannot reach crates.io: vendoring into deploy/offline/vendor"
  rm -rf deploy/offline/vendor
  cargo vendor --locked --versioned-dirs deploy/offline/vendor >"$WORK/vendor.toml"
  echo "$lock" >deploy/offline/vendor/.cargo-lock-sha256
  cat >deploy/offline/config.toml <<'EOF'
# Written by deploy/build-image.sh: the build reads crates from /offline/vendor.
[source.crates-io]
replace-with = "vendored-sources"

[source.vendored-sources]
directory = "/offline/vendor"

[net]
offline = true
EOF
}

make_debian
make_rust
make_postgres
if [ "${1:-}" = "--bases" ]; then exit 0; fi

offline=${FILAMENT_OFFLINE:-}
if [ -z "$offline" ]; then
  if containers_reach_crates_io; then offline=0; else offline=1; fi
fi
if [ "$offline" = 1 ]; then vendor; fi
commit=$(git rev-parse --short HEAD 2>/dev/null || true)
t0=$(seconds)
say "docker build -t filament:latest (commit ${commit:-unknown}, offline $offline)"
docker build --force-rm -t filament:latest \
  --build-arg FILAMENT_GIT_COMMIT="$commit" \
  --build-arg FILAMENT_OFFLINE="$offline" .
say "filament:latest built in $(($(seconds) - t0)) s: $(docker image inspect -f '{{.Size}}' filament:latest) bytes"
