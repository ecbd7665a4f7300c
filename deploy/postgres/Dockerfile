# PostgreSQL from Debian's own package, for deploy/compose.yaml: built on
# the same base as filament's image (deploy/build-image.sh makes it where
# no registry is reachable). Where one is, the official postgres image
# works the same with compose (POSTGRES_USER, POSTGRES_PASSWORD, POSTGRES_DB).
FROM debian:bookworm-slim
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends postgresql-15 \
    && rm -rf /var/lib/apt/lists/* \
    && mkdir -p /var/lib/postgresql/data /run/postgresql \
    && chown -R postgres:postgres /var/lib/postgresql /run/postgresql
COPY entrypoint.sh /usr/local/bin/pg-entrypoint
ENV PATH=/usr/lib/postgresql/15/bin:$PATH PGDATA=/var/lib/postgresql/data
USER postgres
VOLUME ["/var/lib/postgresql/data"]
EXPOSE 5432
HEALTHCHECK --interval=2s --timeout=3s --start-period=20s --retries=5 \
    CMD pg_isready -q -h 127.0.0.1 -U "${POSTGRES_USER:-postgres}" -d "${POSTGRES_DB:-postgres}" || exit 1
# `docker stop` is a fast shutdown (SIGINT): SIGTERM, a smart shutdown,
# would wait for filament's pooled connections to close, which they never do.
STOPSIGNAL SIGINT
ENTRYPOINT ["pg-entrypoint"]
