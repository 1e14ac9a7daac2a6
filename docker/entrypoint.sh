#!/bin/sh
# Terrell container entrypoint: size llvmpipe's rasteriser threads and the render workers to
# the container's CPU quota (cgroup v2 cpu.max or v1 cfs quota), not the host's core count,
# unless LP_NUM_THREADS / TERRELL_WORKERS are set. Then exec `terrell "$@"`.
set -eu

cpus=""
if [ -r /sys/fs/cgroup/cpu.max ]; then
  read -r quota period < /sys/fs/cgroup/cpu.max || true
  if [ "${quota:-max}" != "max" ] && [ "${period:-0}" -gt 0 ]; then
    cpus=$(( (quota + period - 1) / period ))
  fi
elif [ -r /sys/fs/cgroup/cpu/cpu.cfs_quota_us ] && [ -r /sys/fs/cgroup/cpu/cpu.cfs_period_us ]; then
  quota=$(cat /sys/fs/cgroup/cpu/cpu.cfs_quota_us)
  period=$(cat /sys/fs/cgroup/cpu/cpu.cfs_period_us)
  if [ "$quota" -gt 0 ] && [ "$period" -gt 0 ]; then
    cpus=$(( (quota + period - 1) / period ))
  fi
fi
[ -n "$cpus" ] || cpus=$(nproc)
[ "$cpus" -ge 1 ] || cpus=1

# One worker per two CPUs, each context's llvmpipe using its share of the quota.
: "${TERRELL_WORKERS:=$(( cpus >= 2 ? cpus / 2 : 1 ))}"
: "${LP_NUM_THREADS:=$(( cpus / TERRELL_WORKERS > 0 ? cpus / TERRELL_WORKERS : 1 ))}"
export TERRELL_WORKERS LP_NUM_THREADS
echo "terrell-entrypoint: ${cpus} CPU(s): ${TERRELL_WORKERS} worker(s) x LP_NUM_THREADS=${LP_NUM_THREADS}" >&2
exec /usr/local/bin/terrell "$@"
