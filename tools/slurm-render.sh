#!/usr/bin/env bash
# One render across the GPUs of a Slurm allocation: one MPI rank per GPU (docs/multi-device.md).
# Build first with `cargo build --release --features mpi` (OpenMPI with PMIx, as Slurm's srun
# starts it). Rank 0 writes the image, the checkpoint and the report; a rank that dies ends the
# job, and the same command with --resume continues from the last checkpoint.
#
#   sbatch --nodes=2 --ntasks-per-node=4 --gpus-per-task=1 tools/slurm-render.sh \
#       scenes/caustic/scene.gltf out/caustic.exr --time 3600
#
# Each rank renders on its entry of SPPM_DEVICES (a --device list, by its place on its node;
# default: the preferred device of what the rank sees).
#SBATCH --job-name=sppm
#SBATCH --time=02:00:00
set -euo pipefail
scene=${1:?usage: sbatch tools/slurm-render.sh SCENE.gltf OUT.exr [sppm render flags]}
out=${2:?usage: sbatch tools/slurm-render.sh SCENE.gltf OUT.exr [sppm render flags]}
shift 2
resume=()
if [ -f "$out.ckpt" ]; then
    resume=(--resume "$out.ckpt")
fi
devices=()
if [ -n "${SPPM_DEVICES:-}" ]; then
    devices=(--device "$SPPM_DEVICES")
fi
exec srun --mpi=pmix target/release/sppm render "$scene" -o "$out" \
    --checkpoint "$out.ckpt" --checkpoint-every 600 "${resume[@]}" "${devices[@]}" "$@"
