# Orchard Supervisor on Debian 12 (bookworm), Debian's own ROS 1 packages.
#   docker build -f docker/Dockerfile -t orchard-supervisor .
#   docker run --rm -it orchard-supervisor scripts/test
FROM debian:bookworm

ENV DEBIAN_FRONTEND=noninteractive
# The same single package list scripts/setup installs from.
COPY scripts/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && sed -e 's/#.*//' /tmp/debian-packages.txt | awk 'NF {print $1}' \
    | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /orchard
COPY . /orchard
RUN bash scripts/build
CMD ["bash"]
