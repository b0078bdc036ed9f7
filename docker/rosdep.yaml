# rosdep rules for the system (non-ROS) keys our package.xml files use, for Debian 12.
# Debian's python3-rosdep2 ships ROS keys only (/usr/share/python3-rosdep2/debian.yaml);
# rosdep's base.yaml is not reachable offline. Use it as a rosdep source:
#   echo "yaml file://$PWD/docker/rosdep.yaml" > /etc/ros/rosdep/sources.list.d/50-orchard.list
boost: {debian: [libboost-dev]}
eigen: {debian: [libeigen3-dev]}
geographiclib: {debian: [libgeographiclib-dev]}
gtest: {debian: [libgtest-dev, googletest]}
libmrpt-dev: {debian: [libmrpt-dev]}
libopencv-dev: {debian: [libopencv-dev]}
libpcl-all-dev: {debian: [libpcl-dev]}
octomap: {debian: [liboctomap-dev]}
ompl: {debian: [libompl-dev]}
python3-matplotlib: {debian: [python3-matplotlib]}
python3-numpy: {debian: [python3-numpy]}
python3-pyproj: {debian: [python3-pyproj]}
python3-scipy: {debian: [python3-scipy]}
python3-serial: {debian: [python3-serial]}
python3-tqdm: {debian: [python3-tqdm]}
python3-yaml: {debian: [python3-yaml]}
yaml-cpp: {debian: [libyaml-cpp-dev]}
python3-pytest: {debian: [python3-pytest]}
