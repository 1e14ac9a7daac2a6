# Terrell: headless special-relativistic rendering as an HTTP service.
#
#   build:   docker build -f docker/Dockerfile -t terrell .                      (CPU, Mesa llvmpipe)
#            docker build -f docker/Dockerfile --target nvidia -t terrell:nvidia .  (NVIDIA EGL)
#   run:     docker run -p 8080:8080 -v terrell-data:/data terrell
#            docker run --gpus all -p 8080:8080 terrell:nvidia
#
# The build stage uses the same set-up script as the README; the runtime stage carries only
# runtime libraries and runs as a non-root user.

FROM debian:bookworm AS build
COPY scripts/setup.sh /src/scripts/setup.sh
RUN /src/scripts/setup.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTERRELL_BUILD_TESTS=OFF \
        -DTERRELL_WERROR=ON \
    && cmake --build /build --parallel "$(nproc)" \
    && cmake --install /build --prefix /opt/terrell --strip

FROM debian:bookworm AS runtime
# Mesa's EGL (device and surfaceless platforms) and llvmpipe, OSMesa, and the libraries the
# binary links; tini forwards SIGTERM and reaps children.
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 \
        libopenimageio2.4 libtinygltf2d libstb0 libcivetweb1 libprometheus-cpp-core1.0 libssl3 \
        tini \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin terrell \
    && mkdir -p /data && chown terrell:terrell /data
COPY --from=build /opt/terrell/bin/terrell /usr/local/bin/terrell
COPY docker/entrypoint.sh /usr/local/bin/terrell-entrypoint
ENV TERRELL_HOST=0.0.0.0 \
    TERRELL_PORT=8080 \
    TERRELL_DATA_DIR=/data \
    XDG_RUNTIME_DIR=/tmp
VOLUME ["/data"]
EXPOSE 8080
USER terrell
WORKDIR /data
HEALTHCHECK --interval=15s --timeout=5s --start-period=20s --retries=3 \
    CMD ["/usr/local/bin/terrell", "healthcheck"]
ENTRYPOINT ["/usr/bin/tini", "--", "/usr/local/bin/terrell-entrypoint"]
CMD ["serve"]

# NVIDIA hosts: the driver's EGL is mounted by the NVIDIA container toolkit when the graphics
# capability is asked for; libglvnd (libegl1) finds it through this vendor file. Pick the GPU
# with TERRELL_EGL_DEVICE (an index into eglQueryDevicesEXT; `terrell info` lists them).
FROM runtime AS nvidia
USER root
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libglvnd0 libgles2 \
    && rm -rf /var/lib/apt/lists/* \
    && mkdir -p /usr/share/glvnd/egl_vendor.d \
    && printf '{\n  "file_format_version": "1.0.0",\n  "ICD": {"library_path": "libEGL_nvidia.so.0"}\n}\n' \
        > /usr/share/glvnd/egl_vendor.d/10_nvidia.json
ENV NVIDIA_VISIBLE_DEVICES=all \
    NVIDIA_DRIVER_CAPABILITIES=graphics,utility,compute
USER terrell

# The default target is the CPU image.
FROM runtime
