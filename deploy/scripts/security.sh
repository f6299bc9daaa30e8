#!/usr/bin/env bash
# What `./deploy/lift config --security DIR` runs: makes the DDS Security
# files of a run with openssl (nothing is downloaded): one CA (it is both the
# identity CA and the permissions CA), one identity (key + certificate) per
# role, the signed governance (discovery, liveliness and data encrypted,
# unauthenticated participants refused, join access control on) and a signed
# permissions document per identity that says which topics it may publish
# and read. See docs/reliability.md ("Security").
#
#   ./deploy/lift config --security DIR [--domain D] [--days N]
#                        [--identity NAME:ROLE ...] [--revoke NAME ...]
#                        [--renew] [--new-ca] [--plugin-dir DIR]
#   ./deploy/lift config --security DIR --uri NAME [--base FILE]
#
#   --security DIR   where the files go. DIR/ca/ holds the CA key: keep it
#                    on the machine that makes identities, never on a run host.
#                    DIR/<name>/ is everything one process needs (copy only
#                    that to a host): ca.pem, cert.pem, key.pem, crl.pem,
#                    governance.p7s, permissions.p7s (+ .xml), cyclonedds.xml.
#   --domain D       the run's dds.domain (default: any of 0..230)
#   --days N         validity of certificates and permissions (default 365)
#   --identity NAME:ROLE  an extra identity with ROLE's permissions (e.g.
#                    actor-host7:actor), repeatable; the 5 role identities
#                    learner, reward, proposer, actor, monitor always exist.
#   --revoke NAME    revoke identity NAME (e.g. a lost actor host's): its
#                    certificate goes on the CA's revocation list (DIR/crl.pem,
#                    copied into every identity's directory) and DIR/NAME moves
#                    to DIR/revoked/ (a role's own identity is made anew).
#                    Copy the new crl.pem to every host and restart the
#                    processes: they read it at start.
#   --renew          new keys and certificates for every identity, from the
#                    same CA (permissions and governance are always re-signed)
#   --new-ca         a new CA and everything else new (rotation: every host
#                    needs its new directory)
#   --plugin-dir     where libdds_security_{auth,ac,crypto}.so are (default:
#                    found under /usr/lib; Debian: .../libddsc0debian)
#   --uri NAME       print the CYCLONEDDS_URI for identity NAME: the base
#                    Cyclone config (--base FILE, default the shipped
#                    deploy/cyclonedds/localhost.xml) then NAME's security
#                    section. Use it with dds.cyclone_config unset.
#
# Roles and topics (only these, everything else is denied):
#   learner   publishes lift_weights lift_model;  reads lift_trajectory lift_reward lift_task_embedding
#   reward    publishes lift_reward lift_task_embedding;  reads lift_trajectory lift_task
#   proposer  publishes lift_task;  reads lift_scene
#   actor     publishes lift_trajectory lift_scene;  reads lift_task lift_task_embedding lift_weights lift_model
#   monitor   publishes nothing but Status;  reads every lift topic (lift-monitor, lift-dds-probe sub)
#   every role publishes and reads lift_status (the twin check at start).
set -euo pipefail

ROOT="${LIFT_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
say() { printf '\033[1mlift config:\033[0m %s\n' "$*" >&2; }
die() { printf '\033[1;31mlift config: error:\033[0m %s\n' "$1" >&2; exit "${2:-1}"; }
usage() { sed -n '2,48p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }

dir="" domain="" days=365 renew=0 new_ca=0 plugin_dir="" uri_name="" base=""
extra=() revoke=()
while [ $# -gt 0 ]; do
  case "$1" in
    --security) dir="${2:?--security needs a directory}"; shift 2 ;;
    --domain) domain="${2:?}"; shift 2 ;;
    --days) days="${2:?}"; shift 2 ;;
    --identity) extra+=("${2:?}"); shift 2 ;;
    --revoke) revoke+=("${2:?}"); shift 2 ;;
    --renew) renew=1; shift ;;
    --new-ca) new_ca=1; shift ;;
    --plugin-dir) plugin_dir="${2:?}"; shift 2 ;;
    --uri) uri_name="${2:?}"; shift 2 ;;
    --base) base="${2:?}"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" 2 ;;
  esac
done
[ -n "$dir" ] || die "--security DIR is required" 2

# --- --uri: print a role's CYCLONEDDS_URI ------------------------------------
if [ -n "$uri_name" ]; then
  [[ "$uri_name" =~ ^[A-Za-z0-9_-]{1,48}$ ]] || die "identity name '$uri_name' must match [A-Za-z0-9_-]{1,48}" 2
  sec="$(cd "$dir" 2>/dev/null && pwd)/$uri_name/cyclonedds.xml"
  [ -f "$sec" ] || die "$sec is missing: run ./deploy/lift config --security $dir first" 2
  [ -n "$base" ] || base="$ROOT/deploy/cyclonedds/localhost.xml"
  [ -f "$base" ] || die "base config '$base' not found" 2
  base="$(cd "$(dirname "$base")" && pwd)/$(basename "$base")"
  # Cyclone reads a comma-separated list of configs in order, merging them.
  [[ "$base$sec" != *,* ]] || die "paths must not contain ',' (CYCLONEDDS_URI is a comma-separated list)" 2
  echo "file://$base,file://$sec"
  exit 0
fi

# --- generate ------------------------------------------------------------------
command -v openssl >/dev/null 2>&1 || die "openssl is not installed (apt-get install openssl)"
[[ "$days" =~ ^[0-9]+$ ]] && [ "$days" -ge 1 ] || die "--days must be a positive integer" 2
if [ -n "$domain" ]; then
  [[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || die "--domain must be in 0..232" 2
  domains_xml="<id>$domain</id>"
else
  domains_xml="<id_range><min>0</min><max>230</max></id_range>"
fi

if [ -z "$plugin_dir" ]; then
  for d in /usr/lib/*/libddsc0debian /usr/lib/*/ /usr/local/lib /usr/lib; do
    if [ -e "$d/libdds_security_auth.so" ]; then plugin_dir="$d"; break; fi
  done
  [ -n "$plugin_dir" ] || die "libdds_security_auth.so not found: install libddsc0debian or pass --plugin-dir" 2
fi
plugin_dir="${plugin_dir%/}"
for p in auth ac crypto; do
  [ -e "$plugin_dir/libdds_security_$p.so" ] || die "$plugin_dir/libdds_security_$p.so is missing" 2
done

# Topics each role may publish / read (the code: actors/src/actor.cc,
# learner/src/learner.cc, reward_server/server/src/server.cc,
# proposer/src/service.cc; names in common/dds/include/lift/dds/topics.h).
all_topics="lift_scene lift_task lift_task_embedding lift_trajectory lift_reward lift_weights lift_model lift_status"
declare -A pub=(
  [learner]="lift_weights lift_model"
  [reward]="lift_reward lift_task_embedding"
  [proposer]="lift_task"
  [actor]="lift_trajectory lift_scene"
  [monitor]=""
)
declare -A sub=(
  [learner]="lift_trajectory lift_reward lift_task_embedding"
  [reward]="lift_trajectory lift_task"
  [proposer]="lift_scene"
  [actor]="lift_task lift_task_embedding lift_weights lift_model"
  [monitor]="$all_topics"
)
roles=(learner reward proposer actor monitor)
names=("${roles[@]}")
declare -A role_of=()
for r in "${roles[@]}"; do role_of[$r]=$r; done
for e in "${extra[@]}"; do
  [[ "$e" =~ ^([A-Za-z0-9_-]{1,48}):([a-z]+)$ ]] || die "--identity '$e': use NAME:ROLE" 2
  n="${BASH_REMATCH[1]}" r="${BASH_REMATCH[2]}"
  case "$n" in ca|revoked) die "--identity '$e': '$n' is a reserved name" 2 ;; esac
  [ -n "${pub[$r]+x}" ] || die "--identity '$e': role '$r' is not one of ${roles[*]}" 2
  [ -z "${role_of[$n]+x}" ] || [ "${role_of[$n]}" = "$r" ] || die "--identity '$e': '$n' is already a ${role_of[$n]}" 2
  [ -n "${role_of[$n]+x}" ] || names+=("$n")
  role_of[$n]=$r
done
# Identities made earlier with --identity stay (their role is in role.txt).
if [ -d "$dir" ]; then
  for f in "$dir"/*/role.txt; do
    [ -f "$f" ] || continue
    n="$(basename "$(dirname "$f")")"
    [ -n "${role_of[$n]+x}" ] && continue
    r="$(cat "$f")"
    [ -n "${pub[$r]+x}" ] || continue
    names+=("$n") role_of[$n]=$r
  done
fi

umask 077
mkdir -p "$dir/ca"
dir="$(cd "$dir" && pwd)"
[[ "$dir" != *,* ]] || die "the directory must not contain ',' (CYCLONEDDS_URI is a comma-separated list)" 2
ca_key="$dir/ca/ca.key" ca_pem="$dir/ca/ca.pem"
tmp="$(mktemp -d "$dir/.tmp.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
ssl() { openssl "$@" 2>"$tmp/openssl.err" || { cat "$tmp/openssl.err" >&2; die "openssl $1 failed"; }; }

if [ "$new_ca" -eq 1 ] || [ ! -f "$ca_key" ] || [ ! -f "$ca_pem" ]; then
  [ -f "$ca_pem" ] && say "replacing the CA in $dir/ca (every identity is renewed)"
  ssl genpkey -algorithm RSA -pkeyopt rsa_keygen_bits:2048 -out "$tmp/ca.key"
  ssl req -x509 -new -key "$tmp/ca.key" -sha256 -days "$(( days > 3650 ? days : 3650 ))" \
    -subj "/O=lift/OU=$(hostname -s 2>/dev/null || echo host)-$(date -u +%Y%m%dT%H%M%SZ)/CN=lift DDS CA" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$tmp/ca.pem"
  mv -f "$tmp/ca.key" "$ca_key"
  mv -f "$tmp/ca.pem" "$ca_pem"
  renew=1 new_ca=1
  say "made a new CA: $ca_pem"
fi

sign() {  # IN OUT: S/MIME signature by the CA (what the access control plugin reads)
  ssl smime -sign -in "$1" -text -out "$2.tmp" -signer "$ca_pem" -inkey "$ca_key"
  mv -f "$2.tmp" "$2"
}

# The revocation list: DIR/ca/index.txt is the CA's record (openssl ca); the
# CRL is remade on every run (valid --days, like the certificates: an
# expired CRL fails every handshake, so renew both together).
[ "$new_ca" -eq 0 ] || : >"$dir/ca/index.txt"
[ -f "$dir/ca/index.txt" ] || : >"$dir/ca/index.txt"
printf '[ca]\ndefault_ca = lift\n[lift]\ndatabase = %s\ndefault_md = sha256\ndefault_crl_days = %s\n' \
  "$dir/ca/index.txt" "$days" >"$tmp/ca.cnf"
for n in "${revoke[@]}"; do
  [[ "$n" =~ ^[A-Za-z0-9_-]{1,48}$ ]] && [ -f "$dir/$n/cert.pem" ] || die "--revoke '$n': no identity $dir/$n" 2
  serial="$(openssl x509 -noout -serial -in "$dir/$n/cert.pem" | sed 's/^serial=//')"
  ssl ca -config "$tmp/ca.cnf" -keyfile "$ca_key" -cert "$ca_pem" -revoke "$dir/$n/cert.pem"
  mkdir -p "$dir/revoked"
  mv "$dir/$n" "$dir/revoked/$n-$(date -u +%Y%m%dT%H%M%SZ)"
  say "revoked '$n' (certificate serial $serial): copy $dir/crl.pem to every host, restart every process"
  # A role's own identity (learner, ..., actor) is made anew below; an
  # extra one (--identity) is gone.
  case " ${roles[*]} " in
    *" $n "*) ;;
    *) names_tmp=()
       for m in "${names[@]}"; do [ "$m" = "$n" ] || names_tmp+=("$m"); done
       names=("${names_tmp[@]}")
       unset "role_of[$n]" ;;
  esac
done
ssl ca -config "$tmp/ca.cnf" -keyfile "$ca_key" -cert "$ca_pem" -gencrl -out "$tmp/crl.pem"
mv -f "$tmp/crl.pem" "$dir/crl.pem"

not_before="$(date -u -d '-1 hour' +%Y-%m-%dT%H:%M:%S)"
not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"

# The governance: the same for every participant of the domain.
cat >"$tmp/governance.xml" <<EOF
<?xml version="1.0" encoding="utf-8"?>
<!-- lift DDS Security governance, made by ./deploy/lift config --security.
     Every lift topic: discovery, liveliness and data encrypted (AES-GCM),
     submessages signed, read and write access checked against each
     participant's signed permissions. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$domains_xml</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
cp "$tmp/governance.xml" "$dir/governance.xml"
sign "$dir/governance.xml" "$dir/governance.p7s"

topics_xml() {  # TOPIC...
  local t
  for t in "$@"; do printf '            <topic>%s</topic>\n' "$t"; done
}

made=0
for n in "${names[@]}"; do
  r="${role_of[$n]}" d="$dir/$n"
  mkdir -p "$d"
  echo "$r" >"$d/role.txt"
  if [ "$renew" -eq 1 ] || [ ! -f "$d/key.pem" ] || [ ! -f "$d/cert.pem" ]; then
    ssl genpkey -algorithm RSA -pkeyopt rsa_keygen_bits:2048 -out "$tmp/key.pem"
    ssl req -new -key "$tmp/key.pem" -subj "/O=lift/OU=$r/CN=$n" -out "$tmp/req.csr"
    printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' >"$tmp/ext.cnf"
    ssl x509 -req -in "$tmp/req.csr" -CA "$ca_pem" -CAkey "$ca_key" -sha256 -days "$days" \
      -set_serial "0x$(openssl rand -hex 16)" -extfile "$tmp/ext.cnf" -out "$tmp/cert.pem"
    mv -f "$tmp/key.pem" "$d/key.pem"
    mv -f "$tmp/cert.pem" "$d/cert.pem"
    made=$((made + 1))
  fi
  cp "$ca_pem" "$d/ca.pem"
  cp "$dir/governance.p7s" "$d/governance.p7s"
  cp "$dir/crl.pem" "$d/crl.pem"
  subject="$(openssl x509 -noout -subject -nameopt RFC2253 -in "$d/cert.pem" | sed 's/^subject=//')"
  # shellcheck disable=SC2086
  {
    cat <<EOF
<?xml version="1.0" encoding="utf-8"?>
<!-- lift DDS Security permissions of identity '$n' (role $r), made by
     ./deploy/lift config --security. Anything not allowed here is denied. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="lift_$n">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>$domains_xml</domains>
        <publish>
          <topics>
$(topics_xml ${pub[$r]} lift_status)
          </topics>
          <partitions><partition>*</partition></partitions>
        </publish>
EOF
    # Every role reads Status too: each process looks for a twin of its
    # role and id before it starts (dds::RefuseIfTwin).
    reads="${sub[$r]}"
    [[ " $reads " == *" lift_status "* ]] || reads="$reads lift_status"
    cat <<EOF
        <subscribe>
          <topics>
$(topics_xml $reads)
          </topics>
          <partitions><partition>*</partition></partitions>
        </subscribe>
EOF
    cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } >"$d/permissions.xml"
  sign "$d/permissions.xml" "$d/permissions.p7s"
  # The Cyclone security section of this identity. Paths are this
  # directory's unless LIFT_DDS_SECURITY names where it is mounted (a
  # Kubernetes Secret, a copy on another host).
  cat >"$d/cyclonedds.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- lift: DDS Security of identity '$n' (role $r). Append it to the base
     config: CYCLONEDDS_URI="file://BASE.xml,file://$d/cyclonedds.xml"
     (./deploy/lift config --security DIR --uri $n prints it). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <Discovery>
      <!-- Cyclone 0.10.2 aborts creating a topic when topic discovery
           endpoints and security are both on: off in the secure mode. -->
      <EnableTopicDiscoveryEndpoints>false</EnableTopicDiscoveryEndpoints>
    </Discovery>
    <Security>
      <Authentication>
        <Library path="$plugin_dir/libdds_security_auth.so" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:\${LIFT_DDS_SECURITY:-$d}/ca.pem</IdentityCA>
        <IdentityCertificate>file:\${LIFT_DDS_SECURITY:-$d}/cert.pem</IdentityCertificate>
        <PrivateKey>file:\${LIFT_DDS_SECURITY:-$d}/key.pem</PrivateKey>
        <CRL>file:\${LIFT_DDS_SECURITY:-$d}/crl.pem</CRL>
      </Authentication>
      <AccessControl>
        <Library path="$plugin_dir/libdds_security_ac.so" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:\${LIFT_DDS_SECURITY:-$d}/ca.pem</PermissionsCA>
        <Governance>file:\${LIFT_DDS_SECURITY:-$d}/governance.p7s</Governance>
        <Permissions>file:\${LIFT_DDS_SECURITY:-$d}/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="$plugin_dir/libdds_security_crypto.so" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
EOF
  chmod 600 "$d/key.pem"
  chmod 644 "$d/cert.pem" "$d/ca.pem" "$d/crl.pem" "$d/governance.p7s" "$d/permissions.xml" "$d/permissions.p7s" \
    "$d/cyclonedds.xml" "$d/role.txt"
  chmod 755 "$d"
done
chmod 700 "$dir/ca"
chmod 755 "$dir"
chmod 644 "$dir/governance.xml" "$dir/governance.p7s" "$dir/crl.pem" "$ca_pem"

say "wrote $dir: CA $ca_pem, ${#names[@]} identities (${made} new keys): ${names[*]}"
say "valid until $not_after UTC (--days $days); domain ${domain:-0..230}"
cat <<EOT
Launch with it (each process gets its own identity):
  ./deploy/lift launch --config RUN.textproto --security $dir ...
  ./deploy/lift run --security $dir ...
By hand, for one process of role ROLE (dds.cyclone_config must be unset):
  CYCLONEDDS_URI="\$(./deploy/lift config --security $dir --uri ROLE [--base CYCLONE.xml])" lift-ROLE ...
Other hosts need only their role's directory ($dir/<name>/, not $dir/ca/):
  copy it, then set LIFT_DDS_SECURITY=<its path there> (or keep the same path).
EOT
