# Terrell: headless special-relativistic rendering as an HTTP service.
#
#   build:   docker build -f docker/Dockerfile -t terrell .                      (CPU, Mesa llvmpipe)
#            docker build -f docker/Dockerfile --build-arg TERRELL_MESA=bookworm ...  (Mesa 22.3.6)
#            docker build -f docker/Dockerfile --target nvidia -t terrell:nvidia .  (NVIDIA EGL)
#   run:     docker run -p 8080:8080 -v terrell-data:/data terrell
#            docker run --gpus all -p 8080:8080 terrell:nvidia
#
# The build stage uses the same set-up script as the README, Mesa from bookworm-backports
# (25.0.7) unless TERRELL_MESA=bookworm; the runtime stage carries only the files the binary
# loads and runs as a non-root user.

ARG TERRELL_MESA=backports

FROM debian:bookworm AS build
ARG TERRELL_MESA
COPY scripts/setup.sh scripts/mesa-apt.sh /src/scripts/
RUN TERRELL_MESA="$TERRELL_MESA" TERRELL_SETUP_TESTS=0 /src/scripts/setup.sh \
    && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTERRELL_BUILD_TESTS=OFF \
        -DTERRELL_WERROR=ON \
    && cmake --build /build --parallel "$(nproc)" \
    && cmake --install /build --prefix /opt/terrell --strip

# The runtime packages, installed only to take from them what the binary loads: Mesa's EGL
# (device and surfaceless platforms) with llvmpipe, OSMesa, the libraries the binary links, and
# tini (forwards SIGTERM, reaps children). docker/runtime-closure.sh copies their load closure,
# less what the base image already has, into /closure.
FROM debian:bookworm AS runtime-files
ARG TERRELL_MESA
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
COPY scripts/mesa-apt.sh docker/runtime-closure.sh /tmp/
RUN find / -xdev \( -type f -o -type l \) -not -path '/proc/*' | sort > /tmp/base-files.txt \
    && /tmp/mesa-apt.sh "$TERRELL_MESA" \
    && apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 \
        libopenimageio2.4 libtinygltf2d libstb0 libcivetweb1 libprometheus-cpp-core1.0 libssl3 \
        tini \
    && echo "runtime: Mesa $(dpkg-query -W -f='${Version}' libegl-mesa0) (TERRELL_MESA=$TERRELL_MESA)"
COPY --from=build /opt/terrell/bin/terrell /usr/local/bin/terrell
RUN /tmp/runtime-closure.sh /closure /tmp/base-files.txt \
        /usr/local/bin/terrell /usr/bin/tini \
        /usr/lib/x86_64-linux-gnu/libEGL_mesa.so.0 /usr/lib/x86_64-linux-gnu/libOSMesa.so.8 \
        -- /usr/share/glvnd/egl_vendor.d/50_mesa.json /usr/share/drirc.d

FROM debian:bookworm AS runtime
COPY --from=runtime-files /closure/ /
RUN ldconfig \
    && if ldd /usr/local/bin/terrell /usr/lib/x86_64-linux-gnu/libEGL_mesa.so.0 \
            /usr/lib/x86_64-linux-gnu/libOSMesa.so.8 | grep 'not found'; then exit 1; fi \
    && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin terrell \
    && mkdir -p /data && chown terrell:terrell /data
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
