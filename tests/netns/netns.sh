# Sourced by multi-process tests: re-executes the calling script inside a private network namespace with
# loopback multicast, so udpm traffic never leaves this namespace. After sourcing, RIGRECON_NETNS=1 holds.
#   source "$(dirname "$0")/../netns/netns.sh"
if [[ "${RIGRECON_NETNS:-}" != 1 ]]; then
  export RIGRECON_NETNS=1
  if [[ $(id -u) -eq 0 ]]; then
    exec unshare -n -- bash "$0" "$@"
  else
    exec unshare -rn -- bash "$0" "$@"
  fi
fi
ip link set lo up
ip route add 224.0.0.0/4 dev lo
export RIGRECON_UDPM_URL="udpm://239.255.76.67:7667?ttl=0"
