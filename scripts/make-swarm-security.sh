#!/usr/bin/env bash
# DDS Security material for one swarm (issue #10), made with openssl:
# the swarm's certificate authority, one identity per robot, and the
# governance and permissions documents, signed by that authority.
#
#   make-swarm-security.sh init --out DIR --swarm NAME [--robots N] [--domain D|D1-D2] [--days DAYS]
#       A new authority in DIR/ca, the governance document, identities
#       robot-1..robot-N (default 4) and a listen-only identity "monitor".
#   make-swarm-security.sh robot --out DIR --robot K [--swarm NAME] [--days DAYS]
#                                [--not-before DATE --not-after DATE]
#       One more robot identity from DIR's authority (a robot joining the
#       fleet, or a replacement). --swarm grants another swarm's partition
#       instead of DIR's (one authority for a fleet of several swarms).
#       DATE is anything GNU date -d reads, in UTC ("2026-01-01 12:00").
#   make-swarm-security.sh monitor --out DIR [--name NAME] [--days DAYS]
#       A listen-only identity: it may subscribe to the swarm's topics and
#       publish nothing (swarm_dds echo/members, the HIL plant's monitor).
#   make-swarm-security.sh revoke --out DIR --name ID [--days DAYS]
#       Revokes identity ID (robot-K or a monitor's name: a robot lost,
#       stolen or retired) and issues the authority's revocation list anew.
#   make-swarm-security.sh crl --out DIR [--days DAYS]
#       Issues the revocation list anew (the same revocations, a new expiry).
#   Both write DIR/ca/crl.pem, valid for DAYS (default 365), and copy it
#   into every identity folder as identity_crl.pem. A participant with that
#   file refuses every peer whose certificate the list revokes, and its own
#   start if its own is revoked. Copy the new file to every robot (an
#   identity folder, or dds.security.identity_crl). Issue it again with
#   'crl' before it expires: past its expiry the plugins refuse every
#   identity, and firmware_app and swarm_dds refuse to start.
#
# The swarm is the DDS partition NAME on domain D (default 0), the same
# names as the robots' dds.partition and dds.domain; D1-D2 covers a range
# of domains (benchmarks and tests that give each run its own). Each identity gets a
# self-contained folder to copy to its robot, with the file names
# transport::security_files_in() expects:
#   DIR/robot-K/identity_ca.pem      the authority's certificate (identities)
#   DIR/robot-K/permissions_ca.pem   the authority's certificate (permissions)
#   DIR/robot-K/cert.pem, key.pem    the robot's certificate and private key
#   DIR/robot-K/governance.p7s       the swarm's signed governance document
#   DIR/robot-K/permissions.p7s      the robot's signed permissions document
#   DIR/robot-K/security.yaml        the firmware_app config lines that use them
# What the documents say:
#   governance: on domain D only authenticated participants whose
#     permissions allow it may join; discovery, liveliness and every RTPS
#     message are encrypted and authenticated (AES-GCM); on swarm/rules,
#     swarm/leader and swarm/state reads and writes are access-controlled and
#     both the submessages and the sample payloads are encrypted.
#   permissions of robot-K: publish on the three topics in partition NAME
#     and in its identity partition NAME.robot-K, subscribe in NAME, on
#     domain D, from not-before to not-after; everything else denied. Each
#     robot's writers carry its identity partition and the receivers take a
#     sample only from a writer whose identity partition names the sample's
#     robot: a robot can publish its own rules, state and estimate and
#     nobody else's. A monitor may only subscribe.
# Keys are ECDSA P-256 and certificates ecdsa-with-SHA256, as Fast DDS's
# PKI-DH plugin wants. DIR/ca/ca.key signs everything: it never goes on a
# robot (mode 0600); the robots' folders hold no copy of it.
set -euo pipefail

die() {
  echo "make-swarm-security.sh: $*" >&2
  exit 2
}
usage() {
  sed -n '2,52p' "$0"
  exit "${1:-0}"
}

command -v openssl > /dev/null || die "openssl is not installed (scripts/setup-debian.sh installs it)"

[ $# -ge 1 ] || usage 2
action=$1
shift
case "$action" in
  init | robot | monitor | revoke | crl) ;;
  -h | --help) usage 0 ;;
  *) die "unknown command '$action' (init, robot, monitor, revoke or crl)" ;;
esac

name_given=0 out="" swarm="" robots=4 domain="" days=365 robot="" not_before="" not_after="" name=monitor
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || die "$1: needs a value"
  case "$1" in
    --out) out=$2 ;;
    --swarm) swarm=$2 ;;
    --robots) robots=$2 ;;
    --domain) domain=$2 ;;
    --days) days=$2 ;;
    --robot) robot=$2 ;;
    --not-before) not_before=$2 ;;
    --not-after) not_after=$2 ;;
    --name) name=$2 name_given=1 ;;
    *) die "unknown option '$1'" ;;
  esac
  shift 2
done

[ -n "$out" ] || die "--out DIR is required"
is_whole() { [[ "$1" =~ ^[0-9]+$ ]] && [ "${#1}" -le 6 ]; }
# The swarm's name is a DDS partition (1 to 64 characters, as in
# dds.partition) and goes into certificate subjects and XML: letters, digits
# and . _ - only.
check_swarm_name() {
  [[ "$1" =~ ^[A-Za-z0-9._-]{1,64}$ ]] ||
    die "--swarm: '$1' must be 1 to 64 letters, digits, '.', '_' or '-'"
}
is_whole "$days" && [ "$days" -ge 1 ] || die "--days: '$days' must be a whole number of days >= 1"

# UTC dates: the certificate's (YYYYMMDDHHMMSSZ) and the permissions
# document's (YYYY-MM-DDTHH:MM:SS) forms of one instant.
cert_date() { date -u -d "@$1" +%Y%m%d%H%M%SZ; }
xml_date() { date -u -d "@$1" +%Y-%m-%dT%H:%M:%S; }
to_epoch() {
  local epoch
  epoch=$(date -u -d "$2" +%s 2> /dev/null) || die "$1: '$2' is not a date GNU date can read"
  echo "$epoch"
}

ca_dir="$out/ca"
ca_config="$ca_dir/openssl.cnf"

write_ca_config() {
  cat > "$ca_config" << EOF
# openssl ca configuration of this swarm's authority (make-swarm-security.sh).
[ca]
default_ca = swarm_ca
[swarm_ca]
dir = $(cd "$ca_dir" && pwd)
database = \$dir/index.txt
serial = \$dir/serial
crlnumber = \$dir/crlnumber
new_certs_dir = \$dir/issued
certificate = \$dir/ca.pem
private_key = \$dir/ca.key
default_md = sha256
policy = swarm_policy
x509_extensions = robot_certificate
unique_subject = no
copy_extensions = none
email_in_dn = no
[swarm_policy]
organizationName = supplied
commonName = supplied
[robot_certificate]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
[req]
distinguished_name = req_name
prompt = no
[req_name]
[authority]
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
EOF
}

# sign_document IN OUT: S/MIME signature by the authority, in the text mode
# Fast DDS verifies (PKCS7_TEXT).
sign_document() {
  openssl smime -sign -text -in "$1" -out "$2" -signer "$ca_dir/ca.pem" -inkey "$ca_dir/ca.key" \
    2> "$out/.openssl.err" || {
    cat "$out/.openssl.err" >&2
    die "openssl could not sign $1"
  }
}

write_governance() {
  cat > "$out/governance.xml" << EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Governance of swarm $swarm on DDS domain $domain (make-swarm-security.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$(domains_xml)</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>swarm/*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  sign_document "$out/governance.xml" "$out/governance.p7s"
}

# The governance's and permissions' <domains>: one id or a range.
domains_xml() {
  if [[ "$domain" == *-* ]]; then
    echo "<id_range><min>${domain%-*}</min><max>${domain#*-}</max></id_range>"
  else
    echo "<id>$domain</id>"
  fi
}

# topics_block PARTITION...: the swarm's three topics in these partitions.
topics_block() {
  echo "          <topics>"
  echo "            <topic>swarm/rules</topic>"
  echo "            <topic>swarm/leader</topic>"
  echo "            <topic>swarm/state</topic>"
  echo "          </topics>"
  echo "          <partitions>"
  local name
  for name in "$@"; do echo "            <partition>$name</partition>"; done
  echo "          </partitions>"
}

# make_identity NAME PARTITION MAY_PUBLISH START_EPOCH END_EPOCH
make_identity() {
  local id=$1 partition=$2 may_publish=$3 start=$4 end=$5
  local dir="$out/$id"
  [ "$end" -gt "$start" ] || die "$id: --not-after must be later than --not-before"
  rm -rf "$dir"
  mkdir -p "$dir"
  (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$dir/key.pem" \
    2> "$out/.openssl.err") || {
    cat "$out/.openssl.err" >&2
    die "$id: openssl could not make a key"
  }
  openssl req -new -key "$dir/key.pem" -subj "/O=$partition/CN=$id" -config "$ca_config" \
    -out "$dir/request.csr" 2> "$out/.openssl.err" || {
    cat "$out/.openssl.err" >&2
    die "$id: openssl could not make a certificate request"
  }
  openssl ca -batch -config "$ca_config" -notext -in "$dir/request.csr" -out "$dir/cert.pem" \
    -startdate "$(cert_date "$start")" -enddate "$(cert_date "$end")" > /dev/null \
    2> "$out/.openssl.err" || {
    cat "$out/.openssl.err" >&2
    die "$id: the authority could not sign its certificate"
  }
  rm -f "$dir/request.csr"
  # The permissions' subject is the certificate's, as Fast DDS compares them.
  local subject
  subject=$(openssl x509 -in "$dir/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  {
    cat << EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of $id in swarm $partition (make-swarm-security.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$id">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$(xml_date "$start")</not_before>
        <not_after>$(xml_date "$end")</not_after>
      </validity>
      <allow_rule>
        <domains>$(domains_xml)</domains>
EOF
    if [ "$may_publish" = yes ]; then
      # The swarm's partition and the robot's identity partition
      # (transport::identity_partition): only robot-K may write as robot K.
      echo "        <publish>"
      topics_block "$partition" "$partition.$id"
      echo "        </publish>"
    fi
    echo "        <subscribe>"
    topics_block "$partition"
    echo "        </subscribe>"
    cat << EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } > "$dir/permissions.xml"
  sign_document "$dir/permissions.xml" "$dir/permissions.p7s"
  cp "$ca_dir/ca.pem" "$dir/identity_ca.pem"
  cp "$ca_dir/ca.pem" "$dir/permissions_ca.pem"
  cp "$out/governance.p7s" "$dir/governance.p7s"
  [ ! -f "$ca_dir/crl.pem" ] || cp "$ca_dir/crl.pem" "$dir/identity_crl.pem"
  cat > "$dir/security.yaml" << EOF
# firmware_app config lines for $id (under dds:, with partition: $partition
# and domain: $domain). Paths are relative to the config file: copy this
# folder next to it as security/, or write the folder's path.
  security:
    enabled: true
    directory: security
EOF
  echo "$id: $(cd "$dir" && pwd) (valid $(xml_date "$start") to $(xml_date "$end") UTC)"
}

# Validity from --days, or from --not-before/--not-after.
validity() {
  local now start end
  now=$(date -u +%s)
  start=$((now - 300)) # five minutes of slack for robots' clocks
  end=$((now + days * 86400))
  [ -z "$not_before" ] || start=$(to_epoch --not-before "$not_before")
  [ -z "$not_after" ] || end=$(to_epoch --not-after "$not_after")
  echo "$start $end"
}

load_swarm_record() {
  [ -f "$out/swarm.conf" ] || die "$out is not made by 'make-swarm-security.sh init' (no swarm.conf)"
  local recorded_swarm recorded_domain
  recorded_swarm=$(sed -n 's/^swarm=//p' "$out/swarm.conf")
  recorded_domain=$(sed -n 's/^domain=//p' "$out/swarm.conf")
  [ -n "$swarm" ] || swarm=$recorded_swarm
  [ -z "$domain" ] || [ "$domain" = "$recorded_domain" ] ||
    die "--domain: $out's governance is for domain $recorded_domain"
  domain=$recorded_domain
}

# Before the first revocation list of an authority made before revocation
# lists were (its openssl.cnf has no crlnumber).
prepare_crl() {
  [ -f "$ca_dir/ca.key" ] || die "$out has no authority (ca/ca.key)"
  [ -f "$ca_dir/crlnumber" ] || echo 1000 > "$ca_dir/crlnumber"
  write_ca_config
}

# The authority's revocation list, valid for --days, into every identity folder.
issue_crl() {
  openssl ca -config "$ca_config" -gencrl -crldays "$days" -out "$ca_dir/crl.pem" \
    > /dev/null 2> "$out/.openssl.err" || {
    cat "$out/.openssl.err" >&2
    die "the authority could not issue its revocation list"
  }
  local folder copies=0
  for folder in "$out"/*/; do
    [ -f "$folder/cert.pem" ] || continue
    cp "$ca_dir/crl.pem" "$folder/identity_crl.pem"
    copies=$((copies + 1))
  done
  local revoked
  revoked=$(grep -c '^R' "$ca_dir/index.txt" || true)
  echo "revocation list: $(cd "$ca_dir" && pwd)/crl.pem, $revoked revoked, valid until" \
    "$(openssl crl -in "$ca_dir/crl.pem" -noout -nextupdate | sed 's/^nextUpdate=//'), copied" \
    "into $copies identity folders as identity_crl.pem"
}

case "$action" in
  init)
    [ -n "$swarm" ] || die "--swarm NAME is required (the swarm's DDS partition, dds.partition)"
    check_swarm_name "$swarm"
    domain=${domain:-0}
    if [[ "$domain" =~ ^([0-9]{1,3})-([0-9]{1,3})$ ]]; then
      [ "${BASH_REMATCH[1]}" -le "${BASH_REMATCH[2]}" ] && [ "${BASH_REMATCH[2]}" -le 232 ] ||
        die "--domain: '$domain' must be D1-D2 with 0 <= D1 <= D2 <= 232"
    else
      is_whole "$domain" && [ "$domain" -le 232 ] || die "--domain: '$domain' must be 0..232 or D1-D2"
    fi
    is_whole "$robots" && [ "$robots" -ge 1 ] && [ "$robots" -le 256 ] ||
      die "--robots: '$robots' must be 1..256"
    [ ! -e "$ca_dir/ca.key" ] || die "$out already has an authority (ca/ca.key); use a new folder"
    mkdir -p "$ca_dir/issued"
    chmod 700 "$ca_dir"
    : > "$ca_dir/index.txt"
    openssl rand -hex 16 > "$ca_dir/serial"
    write_ca_config
    (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 \
      -out "$ca_dir/ca.key" 2> "$out/.openssl.err") || {
      cat "$out/.openssl.err" >&2
      die "openssl could not make the authority's key"
    }
    openssl req -x509 -new -key "$ca_dir/ca.key" -sha256 -days $((days * 10)) \
      -subj "/O=$swarm/CN=$swarm swarm authority" -config "$ca_config" -extensions authority \
      -out "$ca_dir/ca.pem" 2> "$out/.openssl.err" || {
      cat "$out/.openssl.err" >&2
      die "openssl could not make the authority's certificate"
    }
    printf 'swarm=%s\ndomain=%s\n' "$swarm" "$domain" > "$out/swarm.conf"
    write_governance
    read -r start end < <(validity)
    for k in $(seq 1 "$robots"); do make_identity "robot-$k" "$swarm" yes "$start" "$end"; done
    make_identity monitor "$swarm" no "$start" "$end"
    ;;
  robot)
    load_swarm_record
    check_swarm_name "$swarm"
    is_whole "$robot" && [ "$robot" -ge 1 ] && [ "$robot" -le 256 ] ||
      die "--robot: '$robot' must be a robot id 1..256"
    read -r start end < <(validity)
    make_identity "robot-$robot" "$swarm" yes "$start" "$end"
    ;;
  monitor)
    load_swarm_record
    [[ "$name" =~ ^[A-Za-z0-9._-]{1,64}$ ]] || die "--name: '$name' must be letters, digits, . _ -"
    [[ ! "$name" =~ ^robot- ]] || die "--name: '$name' is a robot's name"
    read -r start end < <(validity)
    make_identity "$name" "$swarm" no "$start" "$end"
    ;;
  revoke)
    load_swarm_record
    [ "$name_given" = 1 ] || die "--name ID is required (robot-K or a monitor's name)"
    [[ "$name" =~ ^[A-Za-z0-9._-]{1,64}$ ]] || die "--name: '$name' must be letters, digits, . _ -"
    [ -f "$out/$name/cert.pem" ] || die "--name: $out/$name/cert.pem not found (no such identity)"
    prepare_crl
    openssl ca -config "$ca_config" -revoke "$out/$name/cert.pem" -crl_reason keyCompromise \
      > /dev/null 2> "$out/.openssl.err" || {
      cat "$out/.openssl.err" >&2
      die "$name: the authority could not revoke its certificate"
    }
    issue_crl
    echo "$name: revoked ($(openssl x509 -in "$out/$name/cert.pem" -noout -serial))"
    ;;
  crl)
    load_swarm_record
    prepare_crl
    issue_crl
    ;;
esac
rm -f "$out/.openssl.err"
