//! Who the controller of a run is, where certificates are configured: the controller signs the
//! run's transcript (run, controller id, both public keys) with its certificate's key in its
//! hello, and a master holding the deployment's CA checks the certificate's chain, its common
//! name (the role `controller`, as the router's access control reads it) and the signature. A
//! fake or squatting controller then holds no key that the master takes: refused, not merely
//! detected. Without certificates the run key still keeps out everyone who was not there at the
//! start; an active attacker present at the start can pose as the controller (docs/protocol.md).

use crate::transport::Security;
use crate::LinkError;
use base64::engine::general_purpose::STANDARD as B64;
use base64::Engine;
use esaa_wire::Hello;
use ring::signature::{EcdsaKeyPair, ECDSA_P256_SHA256_ASN1_SIGNING};
use rustls_pki_types::pem::PemObject;
use rustls_pki_types::{CertificateDer, PrivateKeyDer, TrustAnchor, UnixTime};

/// The common name of a controller's certificate: its role (docs/secure/make-certs.sh).
pub const CONTROLLER_ROLE: &str = "controller";

/// A controller's certificate and key, to sign the runs it serves.
pub struct Identity {
    key: EcdsaKeyPair,
    cert: String,
}

impl Identity {
    /// The identity of `--tls-cert`/`--tls-key`; None without them. Keys are EC P-256 (PKCS#8),
    /// as make-certs.sh makes them.
    pub fn load(security: &Security) -> Result<Option<Self>, LinkError> {
        let (Some(cert), Some(key)) = (&security.tls_cert, &security.tls_key) else {
            return Ok(None);
        };
        let der = CertificateDer::from_pem_file(cert)
            .map_err(|e| LinkError::setting(format_args!("--tls-cert {}", cert.display()), e))?;
        let bad_key = |e: &dyn std::fmt::Display| {
            LinkError::setting(format_args!("--tls-key {}", key.display()), e)
        };
        let pkcs8 = match PrivateKeyDer::from_pem_file(key).map_err(|e| bad_key(&e))? {
            PrivateKeyDer::Pkcs8(k) => k,
            _ => return Err(bad_key(&"not a PKCS#8 EC P-256 key")),
        };
        let key = EcdsaKeyPair::from_pkcs8(
            &ECDSA_P256_SHA256_ASN1_SIGNING,
            pkcs8.secret_pkcs8_der(),
            &ring::rand::SystemRandom::new(),
        )
        .map_err(|e| bad_key(&e))?;
        Ok(Some(Self {
            key,
            cert: B64.encode(der.as_ref()),
        }))
    }

    /// The certificate and signature a hello carries for `transcript`.
    pub fn sign(&self, transcript: &[u8]) -> (String, String) {
        let sig = self
            .key
            .sign(&ring::rand::SystemRandom::new(), transcript)
            .expect("signing with a loaded key");
        (self.cert.clone(), B64.encode(sig.as_ref()))
    }
}

/// Why a controller's hello does not prove it is a controller of the deployment.
#[derive(Debug, thiserror::Error)]
pub enum NotProven {
    #[error("it did not prove its identity (no certificate in its hello)")]
    NoCertificate,
    #[error("a {0} not in base64")]
    Encoding(&'static str),
    #[error("its certificate: {0}")]
    Certificate(webpki::Error),
    #[error("its certificate is not one of this deployment's CA: {0}")]
    Chain(webpki::Error),
    #[error("its certificate is not a controller's (common name {0})")]
    Role(String),
    #[error("its signature of the run does not verify: {0}")]
    Signature(webpki::Error),
}

/// A master's trust: the deployment's CA, to check each controller's hello.
pub struct Trust {
    anchors: Vec<TrustAnchor<'static>>,
}

impl Trust {
    /// The trust of `--tls-ca`; None without it.
    pub fn load(security: &Security) -> Result<Option<Self>, LinkError> {
        let Some(ca) = &security.tls_ca else {
            return Ok(None);
        };
        let bad = |e: &dyn std::fmt::Display| {
            LinkError::setting(format_args!("--tls-ca {}", ca.display()), e)
        };
        let mut anchors = Vec::new();
        for der in CertificateDer::pem_file_iter(ca).map_err(|e| bad(&e))? {
            let der = der.map_err(|e| bad(&e))?;
            let anchor = webpki::anchor_from_trusted_cert(&der).map_err(|e| bad(&e))?;
            anchors.push(anchor.to_owned());
        }
        if anchors.is_empty() {
            return Err(bad(&"no certificate in it"));
        }
        Ok(Some(Self { anchors }))
    }

    /// Whether `hello` proves that a `controller` certificate of this CA signed `transcript`.
    pub fn check(&self, hello: &Hello, transcript: &[u8]) -> Result<(), NotProven> {
        let (Some(cert), Some(sig)) = (&hello.cert, &hello.sig) else {
            return Err(NotProven::NoCertificate);
        };
        let der = CertificateDer::from(
            B64.decode(cert)
                .map_err(|_| NotProven::Encoding("certificate"))?,
        );
        let sig = B64
            .decode(sig)
            .map_err(|_| NotProven::Encoding("signature"))?;
        let cert = webpki::EndEntityCert::try_from(&der).map_err(NotProven::Certificate)?;
        cert.verify_for_usage(
            webpki::ALL_VERIFICATION_ALGS,
            &self.anchors,
            &[],
            UnixTime::now(),
            webpki::KeyUsage::client_auth(),
            None,
            None,
        )
        .map_err(NotProven::Chain)?;
        let name = common_name(der.as_ref());
        if name.as_deref() != Some(CONTROLLER_ROLE) {
            let shown = esaa_wire::bounded(name.as_deref().unwrap_or(""));
            return Err(NotProven::Role(shown));
        }
        cert.verify_signature(webpki::ring::ECDSA_P256_SHA256, transcript, &sig)
            .map_err(NotProven::Signature)
    }
}

/// The subject's common name of a certificate (DER).
fn common_name(der: &[u8]) -> Option<String> {
    let (_, cert) = x509_parser::parse_x509_certificate(der).ok()?;
    let cn = cert.subject().iter_common_name().next()?;
    cn.as_str().ok().map(str::to_owned)
}
