# The lift image for deploy/k8s (every role binary in /opt/lift/bin).
#   docker build -f deploy/k8s/Dockerfile -t lift:0.1.0 .
FROM debian:bookworm AS build
RUN apt-get update && apt-get install -y --no-install-recommends sudo ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# deploy/lift setup installs the apt packages it needs and builds.
RUN LIFT_BUILD_DIR=/src/build ./deploy/lift setup

FROM debian:bookworm
RUN apt-get update && apt-get install -y --no-install-recommends \
      libddsc0debian libtorch1.13 libopenblas0-pthread libprotobuf32 libspdlog1.10 libfmt9 \
      libcurl4 libpng16-16 libgif7 iproute2 procps && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/ /opt/lift/bin/
COPY --from=build /src/deploy/ /opt/lift/deploy/
ENV OPENBLAS_NUM_THREADS=1
# Not root: the manifests also require it (runAsNonRoot, uid 10001).
RUN useradd --uid 10001 --user-group --no-create-home --home-dir /nonexistent lift
USER 10001
