# Stippler service image: Debian 12, built with the project's own scripts.
# docker build -f docker/Dockerfile -t stippler .   then   docker run -p 8080:8080 -v data:/data stippler
FROM debian:12
WORKDIR /src
COPY . /src
RUN scripts/install-deps.sh \
 && cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTIPPLE_BUILD_TESTS=OFF \
          -DSTIPPLE_BUILD_BENCHMARKS=OFF \
 && cmake --build /build \
 && rm -rf /var/lib/apt/lists/*
EXPOSE 8080
VOLUME /data
ENTRYPOINT ["/build/server/stipple-server", "--port", "8080", "--data", "/data", "--host", "0.0.0.0"]
