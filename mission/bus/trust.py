"""Who may sign as which aircraft: the swarm's roster of state-signing certificates.

``mission keys`` gives every aircraft an Ed25519 key and a certificate for it, issued by the
swarm CA, whose common name ``aircraft-<id>`` binds the key to that id (key usage: digital
signature only; no TLS use). ``signers.pem`` holds all of them. A *trust directory* (each
``aircraft-<id>/`` and ``monitor/`` of a deployment) holds:

- ``ca.pem``: the swarm CA (public);
- ``signers.pem``: every aircraft's signing certificate (public);
- ``state-signing.key``: the aircraft's own Ed25519 key (an aircraft's directory only; 0600).

A receiver believes a signing certificate only if the CA issued it, it is in its validity
period, its key is Ed25519 and its name is an aircraft's: a router's or a monitor's certificate
(ECDSA, another name) can never sign as an aircraft, so whoever holds a router key cannot
originate aircraft state.
"""

from __future__ import annotations

import datetime
import re
from dataclasses import dataclass, field
from pathlib import Path

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey
from cryptography.x509.oid import NameOID

from mission.bus.files import write_private
from mission.bus.keys import ID_MAX, ID_MIN
from mission.bus.signing import REPLAY_WINDOW_S, Signer, Verifier
from mission.errors import BusError

CA_FILE = "ca.pem"
SIGNERS_FILE = "signers.pem"
OWN_KEY_FILE = "state-signing.key"
_SIGNER_NAME = re.compile(r"^aircraft-([1-9][0-9]{0,2})$")


def issue_signer(ca_key, ca_cert: x509.Certificate, aircraft_id: int, days: int) -> tuple[Ed25519PrivateKey, bytes]:
    """A new Ed25519 key for ``aircraft_id`` and its CA-signed certificate (PEM)."""
    key = Ed25519PrivateKey.generate()
    now = datetime.datetime.now(datetime.UTC)
    name = x509.Name(
        [
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, "circumnav"),
            x509.NameAttribute(NameOID.ORGANIZATIONAL_UNIT_NAME, "state signing"),
            x509.NameAttribute(NameOID.COMMON_NAME, f"aircraft-{aircraft_id}"),
        ]
    )
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.KeyUsage(True, False, False, False, False, False, False, False, False), critical=True
        )  # digital_signature only
        .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False)
        .sign(ca_key, hashes.SHA256())
    )
    return key, cert.public_bytes(serialization.Encoding.PEM)


def private_pem(key: Ed25519PrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )


def write_trust_dir(directory: Path, ca_pem: bytes, signers_pem: bytes, own_key: Ed25519PrivateKey | None) -> None:
    """The trust files of one host (see the module docstring); refuses to overwrite any."""
    directory.mkdir(mode=0o700, parents=True, exist_ok=True)
    write_private(directory / CA_FILE, ca_pem)  # public, but nobody else's to change
    write_private(directory / SIGNERS_FILE, signers_pem)
    if own_key is not None:
        write_private(directory / OWN_KEY_FILE, private_pem(own_key))


def _signer_entry(
    cert: x509.Certificate, ca: x509.Certificate, now: datetime.datetime, where: Path
) -> tuple[int, Ed25519PublicKey]:
    """(aircraft id, signing key) of a signing certificate; BusError if it is not one to believe."""
    try:
        cert.verify_directly_issued_by(ca)
    except (InvalidSignature, ValueError, TypeError) as exc:  # another CA's, or not a CA's at all
        raise BusError(f"{where}: a certificate not issued by the swarm CA ({type(exc).__name__})") from None
    names = cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)
    match = _SIGNER_NAME.match(str(names[0].value)) if names else None
    if match is None or not ID_MIN <= int(match.group(1)) <= ID_MAX:
        raise BusError(f"{where}: certificate {cert.subject.rfc4514_string()} is not an aircraft's signing certificate")
    key = cert.public_key()
    if not isinstance(key, Ed25519PublicKey):
        raise BusError(f"{where}: aircraft {match.group(1)}'s certificate has no Ed25519 signing key")
    if not cert.not_valid_before_utc <= now <= cert.not_valid_after_utc:
        raise BusError(f"{where}: aircraft {match.group(1)}'s signing certificate is expired or not yet valid")
    return int(match.group(1)), key


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise BusError(f"{path}: cannot read ({exc.strerror}); make the swarm's keys with `mission keys`") from None


@dataclass(frozen=True)
class Trust:
    """A host's trust material: the roster (id -> public key) and, for an aircraft, its signer."""

    directory: Path
    roster: dict[int, Ed25519PublicKey]
    signer: Signer | None = None
    window_s: float = field(default=REPLAY_WINDOW_S)

    def verifier(self) -> Verifier:
        return Verifier(self.roster, self.window_s)


def load_trust(directory: Path, own_id: int | None = None, window_s: float = REPLAY_WINDOW_S) -> Trust:
    """Read and check a trust directory; ``own_id``: this aircraft's (its key must be there and
    match its certificate in the roster). BusError naming the file on anything wrong."""
    directory = Path(directory)
    try:
        ca = x509.load_pem_x509_certificate(_read(directory / CA_FILE))
        certs = x509.load_pem_x509_certificates(_read(directory / SIGNERS_FILE))
    except ValueError as exc:
        raise BusError(f"{directory}: {CA_FILE} or {SIGNERS_FILE} is not PEM certificates ({exc})") from None
    now = datetime.datetime.now(datetime.UTC)
    roster: dict[int, Ed25519PublicKey] = {}
    for cert in certs:
        ident, public = _signer_entry(cert, ca, now, directory / SIGNERS_FILE)
        if ident in roster:
            raise BusError(f"{directory / SIGNERS_FILE}: two signing certificates for aircraft {ident}")
        roster[ident] = public
    signer = None
    if own_id is not None:
        path = directory / OWN_KEY_FILE
        try:
            key = serialization.load_pem_private_key(_read(path), password=None)
        except (ValueError, TypeError) as exc:
            raise BusError(f"{path}: not a PEM private key ({exc})") from None
        if not isinstance(key, Ed25519PrivateKey):
            raise BusError(f"{path}: not an Ed25519 key")
        if own_id not in roster or roster[own_id].public_bytes_raw() != key.public_key().public_bytes_raw():
            raise BusError(f"{path}: not aircraft {own_id}'s signing key in {directory / SIGNERS_FILE}")
        signer = Signer(own_id, key)
    return Trust(directory, roster, signer, window_s)
