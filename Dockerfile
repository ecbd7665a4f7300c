# Multi-stage build: compile with cargo, run on a slim Debian image.
# The build steps are the ones CI runs (cargo build --release --locked).
FROM rust:1-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock build.rs openapi.yaml ./
COPY src ./src
# No .git in the build context: pass the commit for `filament --version`,
# /healthz and /metrics with --build-arg FILAMENT_GIT_COMMIT=$(git rev-parse --short HEAD).
ARG FILAMENT_GIT_COMMIT=
ENV FILAMENT_GIT_COMMIT=${FILAMENT_GIT_COMMIT}
RUN cargo build --release --locked --bin filament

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
HEALTHCHECK --interval=30s --timeout=3s --start-period=5s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# Inside the container the service listens on every interface, so it needs
# a token: `docker run -e FILAMENT_TOKEN=...` (read by `filament serve`).
# Without one it refuses to start and says how to give one; add
# --allow-anonymous to the command only where the network is trusted.
ENTRYPOINT ["filament"]
CMD ["serve", "--addr", "0.0.0.0:8080", "--data", "/data"]
