# The nadir CLI in a small image, for examples/k8s/*.yaml. Build from the repository root:
#   docker build -f examples/k8s/Dockerfile -t nadir:0.1.0 .
FROM rust:1.89-slim AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p nadir

FROM debian:bookworm-slim
COPY --from=build /src/target/release/nadir /usr/local/bin/nadir
ENTRYPOINT ["nadir"]
