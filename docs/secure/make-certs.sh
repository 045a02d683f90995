#!/usr/bin/env bash
# Makes a certificate authority and, signed by it, the certificates of an esaa deployment:
# router, controller, master (and intruder: a valid certificate with no permission, for
# tests). Each certificate's common name is its role, which router.json5's access control
# reads; each names localhost and 127.0.0.1, where the examples connect. Keys are EC P-256.
# Usage: docs/secure/make-certs.sh [DIR] (default: certs), then give each machine ca.pem and its
# own NAME.pem and NAME.key, nothing else.
set -euo pipefail
dir=${1:-certs}
mkdir -p "$dir"
cd "$dir"
openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 3650 \
  -subj "/CN=esaa test CA" -keyout ca.key -out ca.pem 2> /dev/null
for name in router controller master intruder; do
  openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj "/CN=$name" \
    -keyout "$name.key" -out "$name.csr" 2> /dev/null
  printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=CA:FALSE\nkeyUsage=digitalSignature\nextendedKeyUsage=serverAuth,clientAuth\n' > "$name.ext"
  openssl x509 -req -in "$name.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -days 3650 \
    -extfile "$name.ext" -out "$name.pem" 2> /dev/null
  rm "$name.csr" "$name.ext"
done
chmod 600 ./*.key
echo "certificates in $PWD" >&2
