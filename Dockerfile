# syntax=docker/dockerfile:1
# Build: docker build -t tornado-guard .
# Run (SQLite on a volume):   docker run -p 8080:8080 -v tg-data:/data tornado-guard
# Run (PostgreSQL):           docker run -p 8080:8080 -e DATABASE_URL=postgres://user:pass@db/tornado tornado-guard

FROM rust:1-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY migrations ./migrations
COPY data ./data
COPY openapi ./openapi
COPY benches ./benches
RUN cargo build --release --locked --bin tornado-guard

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin tornado \
 && mkdir -p /data && chown tornado /data
COPY --from=build /src/target/release/tornado-guard /usr/local/bin/tornado-guard
COPY --from=build /src/data /usr/share/tornado-guard/data
USER tornado
WORKDIR /data
VOLUME ["/data"]
ENV DATABASE_URL=sqlite:/data/tornado-guard.db \
    TG_LISTEN=0.0.0.0:8080 \
    TG_LOG_FORMAT=json
EXPOSE 8080
HEALTHCHECK --interval=15s --timeout=3s --start-period=10s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["tornado-guard"]
CMD ["serve"]
