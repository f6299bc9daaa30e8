#!/usr/bin/env bash
# What `./deploy/lift config` runs: writes the Cyclone DDS config for a
# multi-host run (unicast peers, multicast off, one interface, large socket
# buffers, a participant index range) and prints the UDP ports to open.
#
#   ./deploy/lift config --peers HOST,HOST,... [--interface NAME | --address IP]
#                        [--out FILE] [--domain D] [--max-participants N]
#                        [--rcvbuf SIZE] [--sndbuf SIZE] [--message-size BYTES]
#                        [--fragment-size BYTES] [--tag TAG]
#   ./deploy/lift config --security DIR [--domain D] [--days N] [--identity NAME:ROLE ...]
#                        [--revoke NAME ...] [--renew] [--new-ca] [--plugin-dir DIR]
#                        | --uri NAME [--base FILE]
#
#   --peers             every host of the run (this one included), names or IPs
#   --interface/--address  the local interface to use (default: the one that
#                       routes to the first other peer, by its address)
#   --out               output file (default: cyclonedds-multihost.xml)
#   --domain            the run's dds.domain, for the port numbers (default 0)
#   --max-participants  DDS processes per host, upper bound (default 32);
#                       Cyclone probes each peer on the ports of indices 0..N
#   --rcvbuf            socket receive buffer minimum (default 4MiB; must not
#                       exceed net.core.rmem_max or processes fail to start)
#   --message-size/--fragment-size  UDP payload sizes (default 65500/62000;
#                       on lossy 1500-MTU links use 8972/8000 or 1472/1400)
#   --tag               Discovery/Tag: isolates experiments sharing hosts
#
# Use it on every host: --set dds.cyclone_config=FILE (or
# CYCLONEDDS_URI=file://FILE). See docs/deployment.md.
#
# --security DIR: DDS Security instead (a CA, an identity per role, signed
# governance and permissions; deploy/scripts/security.sh, whose --help lists
# its options and what each role may publish). Run it once, then launch
# with --security DIR. See docs/reliability.md ("Security").
set -euo pipefail

ROOT="${LIFT_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
say() { printf '\033[1mlift config:\033[0m %s\n' "$*" >&2; }
die() { printf '\033[1;31mlift config: error:\033[0m %s\n' "$1" >&2; exit "${2:-1}"; }

peers="" interface="" address="" out="cyclonedds-multihost.xml" domain=0 max_pi=32
rcvbuf="4MiB" sndbuf="2MiB" msg=65500 frag=62000 tag=""
# --security DIR: the security files, made by security.sh (its own options).
for a in "$@"; do
  if [ "$a" = "--security" ]; then
    for b in "$@"; do
      [ "$b" != "--peers" ] || die "--security and --peers are two commands: run config --peers ... and config --security DIR ..." 2
    done
    exec "$(dirname "${BASH_SOURCE[0]}")/security.sh" "$@"
  fi
done
while [ $# -gt 0 ]; do
  case "$1" in
    --peers) peers="${2:?}"; shift 2 ;;
    --interface) interface="${2:?}"; shift 2 ;;
    --address) address="${2:?}"; shift 2 ;;
    --out) out="${2:?}"; shift 2 ;;
    --domain) domain="${2:?}"; shift 2 ;;
    --max-participants) max_pi="${2:?}"; shift 2 ;;
    --rcvbuf) rcvbuf="${2:?}"; shift 2 ;;
    --sndbuf) sndbuf="${2:?}"; shift 2 ;;
    --message-size) msg="${2:?}"; shift 2 ;;
    --fragment-size) frag="${2:?}"; shift 2 ;;
    --tag) tag="${2:?}"; shift 2 ;;
    -h|--help)
      sed -n '2,33p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
      echo; echo "config --security:"; "$(dirname "${BASH_SOURCE[0]}")/security.sh" --help | sed 's/^/  /'
      exit 0 ;;
    *) die "unknown option '$1' (see --help)" 2 ;;
  esac
done
[ -n "$peers" ] || die "--peers HOST,HOST,... is required" 2
[ -z "$interface" ] || [ -z "$address" ] || die "give --interface or --address, not both" 2
for n in "$domain" "$max_pi" "$msg" "$frag"; do
  [[ "$n" =~ ^[0-9]+$ ]] || die "'$n' is not a non-negative integer" 2
done
[ "$domain" -le 232 ] || die "--domain must be in 0..232" 2
[ "$max_pi" -ge 1 ] && [ "$max_pi" -le 119 ] || die "--max-participants must be in 1..119 (port space)" 2
[ "$frag" -lt "$msg" ] || die "--fragment-size must be below --message-size" 2
[[ "$rcvbuf" =~ ^[0-9]+(B|KiB|MiB|kB|MB)?$ ]] || die "--rcvbuf '$rcvbuf': use e.g. 4MiB" 2
[[ "$sndbuf" =~ ^[0-9]+(B|KiB|MiB|kB|MB)?$ ]] || die "--sndbuf '$sndbuf': use e.g. 2MiB" 2
[ -z "$tag" ] || [[ "$tag" =~ ^[A-Za-z0-9_.-]{1,64}$ ]] || die "--tag must match [A-Za-z0-9_.-]{1,64}" 2

IFS=',' read -r -a peer_list <<<"$peers"
peer_xml=""
for p in "${peer_list[@]}"; do
  [[ "$p" =~ ^[A-Za-z0-9_.:-]+$ ]] || die "peer '$p' is not a host name or address" 2
  peer_xml+="        <Peer Address=\"$p\"/>"$'\n'
done
peer_xml="${peer_xml%$'\n'}"

# The local interface: the source address of the route to the first peer
# that is not this host.
if [ -z "$interface" ] && [ -z "$address" ]; then
  for p in "${peer_list[@]}"; do
    ip_addr="$(getent ahostsv4 "$p" 2>/dev/null | awk 'NR==1{print $1}')"
    [ -n "$ip_addr" ] || continue
    src="$(ip -4 route get "$ip_addr" 2>/dev/null | sed -n 's/.* src \([0-9.]*\).*/\1/p' | awk 'NR == 1')"
    if [ -n "$src" ] && [ "$src" != "$ip_addr" ] && ! ip -4 addr show | grep -q "inet $ip_addr/"; then
      address="$src"
      break
    fi
  done
  [ -n "$address" ] || die "could not tell which interface reaches the peers: pass --interface NAME or --address IP" 2
  say "interface: the one with address $address (routes to the peers)"
fi
if [ -n "$interface" ]; then
  iface_attr="name=\"$interface\""
else
  iface_attr="address=\"$address\""
fi
tag_xml=""
[ -n "$tag" ] && tag_xml="      <Tag>$tag</Tag>"

template="$ROOT/deploy/cyclonedds/multihost.xml.in"
[ -f "$template" ] || die "template $template is missing"
tmp="$(mktemp "${out}.XXXXXX")"
awk -v iface="$iface_attr" -v msg="${msg}B" -v frag="${frag}B" -v pi="$max_pi" \
    -v peers="$peer_xml" -v tag="$tag_xml" -v rcv="$rcvbuf" -v snd="$sndbuf" '
  /^@PEERS@$/ { print peers; next }
  /^@TAG@$/ { if (tag != "") print tag; next }
  { gsub(/@INTERFACE@/, iface); gsub(/@MAX_MESSAGE_SIZE@/, msg); gsub(/@FRAGMENT_SIZE@/, frag);
    gsub(/@MAX_PARTICIPANT_INDEX@/, pi); gsub(/@RCVBUF_MIN@/, rcv); gsub(/@SNDBUF_MIN@/, snd); print }
' "$template" >"$tmp"
mv -f "$tmp" "$out"
say "wrote $out ($(echo "${peer_list[@]}" | wc -w) peers, domain $domain, participant indices 0..$max_pi)"

# Ports (DDSI spec mapping, Cyclone defaults): PB 7400, DG 250, PG 2,
# d1 10 (discovery unicast), d3 11 (user data unicast).
base=$((7400 + 250 * domain))
first=$((base + 10))
last=$((base + 11 + 2 * max_pi))
cat <<EOT
Open UDP ports ${first}-${last} between all peers (domain $domain):
  discovery (SPDP/SEDP) unicast: $((base + 10)) + 2*PI, user data unicast: $((base + 11)) + 2*PI, for participant index PI 0..$max_pi
  e.g. iptables -A INPUT -p udp --dport ${first}:${last} -s <peer network> -j ACCEPT
  (multicast is off, so $base/$((base + 1)) are not needed)
Socket buffers: receive min $rcvbuf must not exceed net.core.rmem_max on every host
  (this host: $(cat /proc/sys/net/core/rmem_max 2>/dev/null || echo '?') bytes); raise with
  sysctl -w net.core.rmem_max=67108864 net.core.wmem_max=67108864
Use it on every host:
  ./deploy/lift launch --config RUN.textproto --set dds.cyclone_config=$(cd "$(dirname "$out")" && pwd)/$(basename "$out") ...
EOT
