#!/usr/bin/env bash
# Makes the DDS Security material (OMG DDS Security 1.1 builtin plugins, as Cyclone DDS 0.10
# implements them) for the socnav roles: one CA, the governance documents and per role an
# identity (key + certificate) and a signed permissions document. OpenSSL CLI only.
#
# Usage: deploy/security/make-identities.sh OUTDIR [--days N] [--domains MIN-MAX]
#                                                  [--force | --reuse-ca]
#   --days N          validity of the CA, the certificates and the permissions, from now (365)
#   --domains MIN-MAX DDS domain ids the governance and permissions cover (0-230: Cyclone DDS's
#                     access control rejects documents naming an id above 230, so with security
#                     on, domains 231 and 232 cannot be used)
#   --force           make everything anew, a new CA included, even if OUTDIR/ca.pem exists
#   --reuse-ca        keep OUTDIR's CA and make everything else anew (renewal; new roles)
#
# Writes (see deploy/security/README.md):
#   OUTDIR/ca.pem, OUTDIR/ca-key.pem                   the identity and permissions CA
#   OUTDIR/governance.p7s                              integrity: metadata SIGN, data NONE
#   OUTDIR/governance-encrypted.p7s                    confidentiality: data ENCRYPT
#   OUTDIR/<role>/{cert.pem,key.pem,permissions.p7s}   per role (permissions.xml beside it)
#   OUTDIR/learner/weights-key.pem, OUTDIR/weights-pub.pem  Ed25519 key that signs the weights,
#                                                      and the public key every receiver trusts
#   OUTDIR/modelserver/checkpoint-{key,pub}.pem        Ed25519 pair of the model server's own
#                                                      checkpoints (it alone writes and reads them)
# The unsigned governance*.xml and permissions.xml stay beside the signed ones for reading only;
# Cyclone reads the .p7s files.
set -euo pipefail

readonly ROLES=(replay learner modelserver actor robot monitor eval)
readonly ORG=socnav
readonly COUNTRY=${SOCNAV_CERT_COUNTRY:-XX} # "XX": ISO 3166 user-assigned; any 2 letters do

# Who may publish (write) and subscribe (read) which topic: "topic:publishers:subscribers".
readonly TOPICS=(
  "socnav_transitions:actor:replay"
  "socnav_watermarks:replay:actor"
  "socnav_episode_results:actor robot eval:monitor"
  "socnav_stats:${ROLES[*]}:monitor"
  "socnav_sample_requests:learner modelserver:replay"
  "socnav_sample_replies:replay:learner modelserver"
  "socnav_policy_weights:learner:actor robot modelserver replay monitor eval"
  "socnav_imagined:modelserver:replay"
)
# Request/reply topics are written and read in the partitions socnav.rr.<client_id> (the replay
# server reads with the pattern socnav.rr.*); all others use the default partition. A permissions
# rule without <partitions> covers only the default partition, so these topics get both.
readonly RR_TOPICS=" socnav_sample_requests socnav_sample_replies "
readonly RR_PARTITION='socnav.rr.*'

usage() { sed -n '5,13s/^# \{0,1\}//p' "$0" >&2; exit 2; }
die() { echo "make-identities: $*" >&2; exit 1; }

outdir=""
days=365
dom_min=0
dom_max=230
mode=new
while (($#)); do
  case $1 in
    --days) (($# >= 2)) || usage; days=$2; shift 2 ;;
    --domains) (($# >= 2)) || usage; [[ $2 =~ ^([0-9]+)-([0-9]+)$ ]] || die "--domains wants MIN-MAX, not '$2'"
      dom_min=$((10#${BASH_REMATCH[1]})); dom_max=$((10#${BASH_REMATCH[2]})); shift 2 ;;
    --force) mode=force; shift ;;
    --reuse-ca) mode=reuse; shift ;;
    -h | --help) usage ;;
    -*) die "unknown option '$1'" ;;
    *) [[ -z $outdir ]] || usage; outdir=$1; shift ;;
  esac
done
[[ -n $outdir ]] || usage
[[ $days =~ ^[1-9][0-9]*$ ]] || die "--days wants a positive whole number, not '$days'"
((dom_min <= dom_max)) || die "--domains: MIN is above MAX"
# Cyclone's access control parser (0.10.2, still so in master) fails on any domain id above 230
# in either document ("Can not parse governance file"), though DDSI ports allow ids up to 232.
((dom_max <= 230)) || die "--domains: Cyclone DDS security cannot cover domain ids above 230"
command -v openssl >/dev/null || die "openssl not found"

mkdir -p "$outdir"
outdir=$(cd "$outdir" && pwd)
case $mode in
  new) [[ ! -e $outdir/ca.pem ]] || die "$outdir/ca.pem exists: --force makes a new CA, --reuse-ca keeps it" ;;
  reuse) [[ -f $outdir/ca.pem && -f $outdir/ca-key.pem ]] || die "--reuse-ca: no $outdir/ca.pem and ca-key.pem" ;;
esac

umask 077 # keys are born 0600; public files are opened up below
# Everything is made in $tmp first and moved into OUTDIR at the end, so a failure leaves OUTDIR as
# it was.
tmp=$(mktemp -d "$outdir/.make-identities.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# ECDSA P-256: one of the two key types the builtin authentication plugin accepts (the other is
# RSA 2048); much cheaper to make and to sign/verify with in the handshake, smaller messages.
new_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -pkeyopt ec_param_enc:named_curve -out "$1" 2>/dev/null; }
serial() { echo "0x$(openssl rand -hex 16)"; }

# ---- the CA (signs identities and, as permissions CA, the governance and permissions) ---------
if [[ $mode != reuse ]]; then
  new_key "$tmp/ca-key.pem"
  # digitalSignature too: the CA signs the S/MIME documents itself (OpenSSL's smime_sign check).
  openssl req -new -x509 -sha256 -key "$tmp/ca-key.pem" -days "$days" -set_serial "$(serial)" \
    -subj "/C=$COUNTRY/O=$ORG/CN=$ORG-dds-ca" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -addext "subjectKeyIdentifier=hash" -out "$tmp/ca.pem"
  chmod 644 "$tmp/ca.pem"
  ca=$tmp/ca.pem ca_key=$tmp/ca-key.pem
else
  ca=$outdir/ca.pem ca_key=$outdir/ca-key.pem
  openssl x509 -in "$ca" -noout -checkend $((days * 86400)) >/dev/null ||
    echo "make-identities: warning: $ca expires before the $days days are over" >&2
fi

sign() { # sign IN.xml OUT.p7s: S/MIME (clear text, signer certificate included)
  openssl smime -sign -text -md sha256 -in "$1" -signer "$ca" -inkey "$ca_key" -out "$2"
  openssl smime -verify -text -CAfile "$ca" -purpose smimesign -in "$2" -out /dev/null 2>/dev/null ||
    die "cannot verify $2 against $ca"
}

now=$(date -u +%s)
not_before=$(date -u -d "@$now" +%Y-%m-%dT%H:%M:%SZ)
not_after=$(date -u -d "@$((now + days * 86400))" +%Y-%m-%dT%H:%M:%SZ)
domains_xml="<domains><id_range><min>$dom_min</min><max>$dom_max</max></id_range></domains>"

# ---- governance ---------------------------------------------------------------------------------
# One topic rule for every topic ("*"): read and write access control on, so the permissions decide
# who may read and write what (and <default>DENY</default> there refuses unlisted topics).
# Built-in topics (DCPSParticipant, DCPSPublication, ...) are not governed by topic rules.
# rtps_protection_kind SIGN: every RTPS message between authenticated participants carries a MAC,
# so also the submessages outside the protected endpoints' (INFO_TS, INFO_DST) can't be forged.
governance() { # governance DISCOVERY LIVELINESS RTPS METADATA DATA
  cat <<EOF
<?xml version="1.0" encoding="utf-8"?>
<!-- made by deploy/security/make-identities.sh on $not_before -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains_xml
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$1</discovery_protection_kind>
      <liveliness_protection_kind>$2</liveliness_protection_kind>
      <rtps_protection_kind>$3</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$4</metadata_protection_kind>
          <data_protection_kind>$5</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}
# Integrity: everything authenticated and signed, payloads in the clear (cheap for big samples).
governance SIGN SIGN SIGN SIGN NONE >"$tmp/governance.xml"
# Confidentiality: payloads and discovery data encrypted (data ENCRYPT, submessages signed).
governance ENCRYPT SIGN SIGN SIGN ENCRYPT >"$tmp/governance-encrypted.xml"
for g in governance governance-encrypted; do
  sign "$tmp/$g.xml" "$tmp/$g.p7s"
  chmod 644 "$tmp/$g.xml" "$tmp/$g.p7s"
done

# ---- the roles ----------------------------------------------------------------------------------
has() { [[ " $1 " == *" $2 "* ]]; } # has "WORD LIST" WORD

criteria() { # criteria publish|subscribe ROLE: the <publish>/<subscribe> blocks of ROLE's grant
  local kind=$1 role=$2 entry topic pubs subs who plain="" rr=""
  for entry in "${TOPICS[@]}"; do
    IFS=: read -r topic pubs subs <<<"$entry"
    if [[ $kind == publish ]]; then who=$pubs; else who=$subs; fi
    has "$who" "$role" || continue
    if has "$RR_TOPICS" "$topic"; then rr+="<topic>$topic</topic>"; else plain+="<topic>$topic</topic>"; fi
  done
  # No <partitions>: the default partition only.
  [[ -z $plain ]] || printf '        <%s>\n          <topics>%s</topics>\n        </%s>\n' "$kind" "$plain" "$kind"
  [[ -z $rr ]] || printf '        <%s>\n          <topics>%s</topics>\n          <partitions><partition></partition><partition>%s</partition></partitions>\n        </%s>\n' \
    "$kind" "$rr" "$RR_PARTITION" "$kind"
}

for role in "${ROLES[@]}"; do
  d=$tmp/$role
  mkdir -p "$d"
  new_key "$d/key.pem"
  openssl req -new -sha256 -key "$d/key.pem" -subj "/C=$COUNTRY/O=$ORG/CN=$role" -out "$d/req.csr"
  openssl x509 -req -sha256 -in "$d/req.csr" -CA "$ca" -CAkey "$ca_key" -set_serial "$(serial)" \
    -days "$days" -extfile <(printf '%s\n' "basicConstraints=critical,CA:FALSE" \
      "keyUsage=critical,digitalSignature,keyAgreement" "subjectKeyIdentifier=hash" \
      "authorityKeyIdentifier=keyid") -out "$d/cert.pem" 2>/dev/null
  rm -f "$d/req.csr"
  openssl verify -CAfile "$ca" "$d/cert.pem" >/dev/null || die "cannot verify $role/cert.pem"
  # The permissions' subject_name is the certificate's subject in RFC 2253 form (CN=...,O=...,C=...).
  subject=$(openssl x509 -in "$d/cert.pem" -noout -subject -nameopt RFC2253)
  subject=${subject#subject=}
  cat >"$d/permissions.xml" <<EOF
<?xml version="1.0" encoding="utf-8"?>
<!-- made by deploy/security/make-identities.sh on $not_before: role $role -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="socnav_$role">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        $domains_xml
$(criteria publish "$role")
$(criteria subscribe "$role")
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$d/permissions.xml" "$d/permissions.p7s"
  chmod 644 "$d/cert.pem" "$d/permissions.xml" "$d/permissions.p7s"
  chmod 600 "$d/key.pem"
  chmod 755 "$d"
done

# ---- the weights signing keys (end to end: common/weights/weights_signature.h) ----------------
# Ed25519: the learner signs every weights blob with learner/weights-key.pem and every receiver
# trusts weights-pub.pem; the model server signs its checkpoints with a pair of its own.
bash "$(dirname "$(readlink -f "$0")")/make-weights-keys.sh" "$tmp" --force

# ---- into OUTDIR --------------------------------------------------------------------------------
for role in "${ROLES[@]}"; do
  rm -rf "${outdir:?}/$role"
  mv "$tmp/$role" "$outdir/$role"
done
mv -f "$tmp"/governance*.xml "$tmp"/governance*.p7s "$tmp/weights-pub.pem" "$outdir/"
[[ $mode == reuse ]] || mv -f "$tmp/ca-key.pem" "$tmp/ca.pem" "$outdir/"

echo "made in $outdir: ca.pem, governance.p7s, governance-encrypted.p7s, weights-pub.pem;" \
  "roles: ${ROLES[*]} (learner/weights-key.pem signs the weights," \
  "modelserver/checkpoint-key.pem the model server's checkpoints)"
echo "valid $not_before .. $not_after; domains $dom_min-$dom_max"
