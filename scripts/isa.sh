# Sourced by scripts/run and scripts/test: Embree's kernel set that matches a build's
# instruction set, so that a build for an older CPU also runs Embree's code for that CPU
# (FOOS_EMBREE_ISA, docs/viewing.md). Leaves a FOOS_EMBREE_ISA that is already set alone.
foos_match_embree_isa() {
  case "$1" in
    x86-64-v2) export FOOS_EMBREE_ISA=${FOOS_EMBREE_ISA:-sse4.2} ;;
    x86-64-v3) export FOOS_EMBREE_ISA=${FOOS_EMBREE_ISA:-avx2} ;;
    x86-64-v4) export FOOS_EMBREE_ISA=${FOOS_EMBREE_ISA:-avx512} ;;
  esac
}
