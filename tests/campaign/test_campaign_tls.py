"""A campaign against a TLS-only scheduler (encryption required), with the certificate files of the campaign."""

from __future__ import annotations

import datetime
import ipaddress
import json

import pytest

from fri_mpc.campaign import TlsFiles, run_campaign

x509 = pytest.importorskip("cryptography.x509")


def _write_pki(d):
    """A throw-away CA and one certificate for 127.0.0.1 signed by it (PEM files in ``d``)."""
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    now = datetime.datetime.now(datetime.timezone.utc)
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca_name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "fri-mpc test CA")])
    ca = (x509.CertificateBuilder().subject_name(ca_name).issuer_name(ca_name).public_key(ca_key.public_key())
          .serial_number(1).not_valid_before(now - datetime.timedelta(hours=1)).not_valid_after(now + datetime.timedelta(days=1))
          .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True).sign(ca_key, hashes.SHA256()))
    key = ec.generate_private_key(ec.SECP256R1())
    cert = (x509.CertificateBuilder().subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "127.0.0.1")]))
            .issuer_name(ca_name).public_key(key.public_key()).serial_number(2)
            .not_valid_before(now - datetime.timedelta(hours=1)).not_valid_after(now + datetime.timedelta(days=1))
            .add_extension(x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]), critical=False)
            .sign(ca_key, hashes.SHA256()))
    pem = serialization.Encoding.PEM
    (d / "ca.pem").write_bytes(ca.public_bytes(pem))
    (d / "cert.pem").write_bytes(cert.public_bytes(pem))
    (d / "key.pem").write_bytes(key.private_bytes(pem, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()))
    return TlsFiles(str(d / "ca.pem"), str(d / "cert.pem"), str(d / "key.pem"))


def test_tls_scheduler(tmp_path, write_campaign):
    from distributed import LocalCluster
    from distributed.security import Security

    files = _write_pki(tmp_path)
    sec = Security(tls_ca_file=files.ca_file, tls_scheduler_cert=files.cert_file, tls_scheduler_key=files.key_file,
                   tls_worker_cert=files.cert_file, tls_worker_key=files.key_file, tls_client_cert=files.cert_file,
                   tls_client_key=files.key_file, require_encryption=True)
    path = write_campaign(tmp_path, samples=2, duration_s=0.5)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tls://", host="127.0.0.1",
                      security=sec, dashboard_address=None, silence_logs=50) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tls://")
        res = run_campaign(path, engine="dask", scheduler=address, tls=files, out=tmp_path / "tls", progress=False,
                           figures=False)
        assert res.recorded == 2 and res.errors == 0
    lines = (tmp_path / "tls" / "tasks.jsonl").read_text().splitlines()
    assert len(lines) == 2 and all(json.loads(x)["error"] is None for x in lines)
