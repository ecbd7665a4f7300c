# Multi-stage build: compile with cargo, run on a slim Debian image.
#
#   docker build -t filament --build-arg FILAMENT_GIT_COMMIT=$(git rev-parse --short HEAD) .
#
# With no container registry (the base images cannot be pulled) or no
# crates.io from inside the build, deploy/build-image.sh makes the base
# images under these same names, vendors the crates and builds this file.
FROM rust:1-slim-bookworm AS build
WORKDIR /src
# Offline builds only (deploy/build-image.sh sets FILAMENT_OFFLINE=1 when a
# container cannot reach crates.io): cargo reads the crates it vendored into
# deploy/offline/. Otherwise that directory holds only its README.
ARG FILAMENT_OFFLINE=0
COPY deploy/offline/ /offline/
RUN if [ "$FILAMENT_OFFLINE" = 1 ]; then mkdir -p .cargo && cp /offline/config.toml .cargo/config.toml; fi
# The image's binary carries no debug info (the release profile keeps some
# for profiling) and no symbols.
ENV CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_STRIP=symbols
# Dependencies first, from the manifests alone, so that this layer is
# reused while only src/ changes.
COPY Cargo.toml Cargo.lock build.rs ./
RUN mkdir src && echo 'fn main() {}' >src/main.rs && touch src/lib.rs \
    && cargo build --release --locked --bin filament \
    && rm -rf src target/release/filament target/release/deps/filament-* \
        target/release/deps/libfilament-* target/release/.fingerprint/filament-*
COPY openapi.yaml ./
COPY src ./src
# No .git in the build context: pass the commit for `filament --version`,
# /healthz and /metrics with --build-arg FILAMENT_GIT_COMMIT=$(git rev-parse --short HEAD).
ARG FILAMENT_GIT_COMMIT=
ENV FILAMENT_GIT_COMMIT=${FILAMENT_GIT_COMMIT}
# The steps CI runs (cargo build --release --locked).
RUN touch src/main.rs src/lib.rs && cargo build --release --locked --bin filament

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl ca-certificates \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin filament \
    && mkdir -p /data && chown filament /data
COPY --from=build /src/target/release/filament /usr/local/bin/filament
USER filament
WORKDIR /data
VOLUME ["/data"]
EXPOSE 8080
# Readiness (docs/operations.md): 503 while the store cannot be reached or
# the process drains. A `filament worker` container serves no HTTP: run it
# with --no-healthcheck (deploy/compose.yaml disables it).
HEALTHCHECK --interval=5s --timeout=3s --start-period=10s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/readyz || exit 1
# Inside the container the service listens on every interface, so it needs
# a token: `docker run -e FILAMENT_TOKEN=...` (read by `filament serve`).
# Without one it refuses to start and says how to give one; add
# --allow-anonymous to the command only where the network is trusted.
ENTRYPOINT ["filament"]
CMD ["serve", "--addr", "0.0.0.0:8080", "--data", "/data"]
