# SPDX-License-Identifier: Apache-2.0
# gkplan in a container: every binary (gkplan-server, gkplan, gkplan-simworld,
# gkplan-perception, gkplan-bridge) on Debian 12. Build from the repository root:
#   docker build -f deploy/Dockerfile -t gkplan:latest .
# The default command is the planning service, with its health port:
#   docker run --rm -p 50051:50051 -p 50052:50052 gkplan:latest
# docs/deployment.md (compose.yaml, kubernetes/) uses this image.

# ---- build: the toolchain and the -dev packages of deploy/install-deps.sh ----
FROM debian:12 AS build
COPY deploy/install-deps.sh /src/deploy/install-deps.sh
RUN bash /src/deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
WORKDIR /src
RUN cmake --preset default -DGKPLAN_BUILD_TESTS=OFF -DGKPLAN_BUILD_BENCH=OFF \
 && cmake --build build -j "$(nproc)" \
      --target gkplan-server gkplan gkplan-simworld gkplan-perception gkplan-bridge
# The runtime gets the binaries and exactly the shared libraries they load
# (from ldd), but not glibc's own, which debian:12-slim already has in the
# same version.
RUN set -eu; \
    mkdir -p /out/opt/gkplan/bin /out/opt/gkplan/lib /out/opt/gkplan/deploy; \
    for b in gkplan-server gkplan gkplan-simworld gkplan-perception gkplan-bridge; do \
      cp "build/bin/$b" /out/opt/gkplan/bin/; \
    done; \
    ldd /out/opt/gkplan/bin/* | awk '$2 == "=>" && $3 ~ /^\// { print $3 }' | sort -u \
      | grep -Ev '/(libc|libm|libdl|libpthread|librt|libresolv|ld-linux[^/]*)\.so' \
      | xargs -r cp -L -t /out/opt/gkplan/lib/; \
    cp -r deploy/cyclonedds deploy/robots /out/opt/gkplan/deploy/

# ---- runtime: binaries, their libraries, the DDS configurations, the arm ----
# /var/lib/gkplan: where the bridge writes episode reports (compose.yaml).
FROM debian:12-slim AS runtime
LABEL org.opencontainers.image.title="gkplan" \
      org.opencontainers.image.description="gkplan: planning to open articulated objects under model uncertainty" \
      org.opencontainers.image.licenses="Apache-2.0"
COPY --from=build /out/ /
RUN echo /opt/gkplan/lib > /etc/ld.so.conf.d/gkplan.conf && ldconfig \
 && useradd --system --uid 10001 --user-group --no-create-home --shell /usr/sbin/nologin gkplan \
 && mkdir -p /var/lib/gkplan && chown 10001:10001 /var/lib/gkplan
ENV PATH=/opt/gkplan/bin:$PATH
USER 10001:10001
WORKDIR /opt/gkplan
# 50051: gkplan.v1.Planner (TLS and tokens when configured);
# 50052: grpc.health.v1.Health only, plaintext, for probes and load balancers.
EXPOSE 50051 50052
ENTRYPOINT ["/opt/gkplan/bin/gkplan-server"]
CMD ["--listen", "0.0.0.0:50051", "--health-listen", "0.0.0.0:50052"]
