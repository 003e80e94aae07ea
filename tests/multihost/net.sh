#!/usr/bin/env bash
# Test hosts for tests/multihost and bench/multihost.sh: network namespaces that act as hosts
# on one LAN, with their own addresses and multicast routes, and no way out.
#
#   net.sh up PREFIX [N]   namespaces PREFIX-h1 .. PREFIX-hN, each with lo and one veth, eth0
#                          (10.231.0.i/24), whose peers are ports of bridge br0 in namespace
#                          PREFIX-br; the only routes: the /24 and 224.0.0.0/4 on eth0 (no
#                          default route). No link reaches any other namespace.
#   net.sh counters PREFIX [N]   packets: "hosts_tx BRIDGE_RX" (every host's eth0 sent, the
#                          bridge's ports received), and the bridge's ports (must be v1 .. vN)
#   net.sh down PREFIX [N] removes them all (also after a partial up)
# Needs root (ip netns). Every command is bounded.
set -euo pipefail
cmd=$1; p=$2; n=${3:-3}
case "$cmd" in
  up)
    ip netns add "$p-br"
    ip -n "$p-br" link set lo up
    ip netns exec "$p-br" sysctl -qw net.ipv6.conf.all.disable_ipv6=1
    ip netns exec "$p-br" sysctl -qw net.ipv6.conf.default.disable_ipv6=1
    ip -n "$p-br" link add br0 type bridge mcast_snooping 0
    ip -n "$p-br" link set br0 up
    for i in $(seq 1 "$n"); do
      ip netns add "$p-h$i"
      ip -n "$p-br" link add "v$i" type veth peer name eth0 netns "$p-h$i"
      ip -n "$p-br" link set "v$i" master br0 up
      ip -n "$p-h$i" link set lo up
      # IPv4 only: no IPv6 neighbour discovery on the bridge, every packet there is the run's.
      ip netns exec "$p-h$i" sysctl -qw net.ipv6.conf.all.disable_ipv6=1
      ip netns exec "$p-h$i" sysctl -qw net.ipv6.conf.default.disable_ipv6=1
      ip -n "$p-h$i" addr add "10.231.0.$i/24" dev eth0
      ip -n "$p-h$i" link set eth0 up
      ip -n "$p-h$i" route add 224.0.0.0/4 dev eth0
    done
    ;;
  counters)
    # The counters are read one after the other: a packet sent between a host's read and its
    # port's (a late IGMP report or ARP as the run's sockets close) would count on one side
    # only. So read until two readings 50 ms apart agree (at most 20 times).
    read_all() {
      local tx=0 rx=0 i
      for i in $(seq 1 "$n"); do
        tx=$((tx + $(ip netns exec "$p-h$i" cat /sys/class/net/eth0/statistics/tx_packets)))
        rx=$((rx + $(ip netns exec "$p-br" cat "/sys/class/net/v$i/statistics/rx_packets")))
      done
      echo "$tx $rx"
    }
    last=$(read_all)
    for _ in $(seq 1 20); do
      sleep 0.05
      now=$(read_all)
      [ "$now" = "$last" ] && break
      last=$now
    done
    echo "$last"
    ip -n "$p-br" -o link show master br0 | awk -F': ' '{print $2}' | sed 's/@.*//' | sort | tr '\n' ' '
    echo
    ;;
  down)
    for i in $(seq 1 "$n"); do ip netns del "$p-h$i" 2>/dev/null || true; done
    ip netns del "$p-br" 2>/dev/null || true
    ;;
  *) echo "net.sh: up|counters|down PREFIX [N]" >&2; exit 2 ;;
esac
