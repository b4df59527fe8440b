#!/usr/bin/env bash
# Installs what sppm needs on a Debian or Ubuntu machine, and nothing that is already there:
# the Vulkan loader, Mesa's lavapipe (a Vulkan device on the CPU, used where there is no GPU),
# the Khronos validation layer (the tests turn it on), a C++ compiler (glslang is built from
# source by cargo), and for the `mpi` feature (renders across machines; the tests build it)
# OpenMPI and libclang (the MPI bindings are generated at build time). Safe to run any number
# of times. Without root or apt it prints what to install instead.
set -euo pipefail

packages=(libvulkan1 mesa-vulkan-drivers vulkan-validationlayers g++ openmpi-bin libopenmpi-dev libclang-dev)

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if ! command -v cargo >/dev/null 2>&1; then
    echo "sppm setup: cargo is not installed; install Rust (https://rustup.rs) and run this again" >&2
    exit 1
fi

if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    echo "sppm setup: missing ${missing[*]}; this is not a Debian-like system, install the" >&2
    echo "equivalent packages (a Vulkan loader, Mesa's lavapipe or a GPU driver, the Khronos" >&2
    echo "validation layer, a C++ compiler) with your package manager" >&2
    exit 1
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        sudo=(sudo)
    else
        echo "sppm setup: missing ${missing[*]}; run as root: apt-get install ${missing[*]}" >&2
        exit 1
    fi
fi

echo "sppm setup: installing ${missing[*]}" >&2
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
