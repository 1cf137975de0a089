# The image the manifests run: pgrad built from this repository.
#   docker build -f scripts/cluster/kubernetes/Dockerfile -t pgrad:latest .
FROM rust:1-bookworm AS build
WORKDIR /src
# Only what the build reads (not target/).
COPY Cargo.toml Cargo.lock ./
COPY src src
RUN cargo build --release --locked && cp target/release/pgrad /usr/local/bin/pgrad

FROM debian:bookworm-slim
COPY --from=build /usr/local/bin/pgrad /usr/local/bin/pgrad
ENTRYPOINT ["pgrad"]
