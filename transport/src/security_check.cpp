// check_security_files: why the security plugins would refuse an identity,
// found with OpenSSL (which Fast DDS's plugins use), since Fast DDS 2.9 logs
// some refusals (an expired certificate among them) with no reason.
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <array>
#include <ctime>
#include <memory>
#include <string>

#include "swarm/transport/participant_qos.hpp"

namespace swarm::transport {

namespace {

struct BioFree {
  void operator()(BIO* bio) const noexcept { BIO_free(bio); }
};
struct X509Free {
  void operator()(X509* certificate) const noexcept { X509_free(certificate); }
};
struct StoreFree {
  void operator()(X509_STORE* store) const noexcept { X509_STORE_free(store); }
};
struct StoreContextFree {
  void operator()(X509_STORE_CTX* context) const noexcept { X509_STORE_CTX_free(context); }
};
struct KeyFree {
  void operator()(EVP_PKEY* key) const noexcept { EVP_PKEY_free(key); }
};
struct Pkcs7Free {
  void operator()(PKCS7* document) const noexcept { PKCS7_free(document); }
};
struct CrlFree {
  void operator()(X509_CRL* list) const noexcept { X509_CRL_free(list); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Certificate = std::unique_ptr<X509, X509Free>;
using Store = std::unique_ptr<X509_STORE, StoreFree>;

std::string openssl_reason() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0)
    return "unreadable";
  std::array<char, 256> text{};
  ERR_error_string_n(code, text.data(), text.size());
  return text.data();
}

Certificate read_certificate(const std::string& path) {
  const Bio in(BIO_new_file(path.c_str(), "r"));
  if (!in)
    return nullptr;
  return Certificate(PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr));
}

// The PEM revocation list at `path`, or null.
std::unique_ptr<X509_CRL, CrlFree> read_revocation_list(const std::string& path) {
  const Bio in(BIO_new_file(path.c_str(), "r"));
  return std::unique_ptr<X509_CRL, CrlFree>(
      in ? PEM_read_bio_X509_CRL(in.get(), nullptr, nullptr, nullptr) : nullptr);
}

std::string asn1_time_text(const ASN1_TIME* time) {
  std::tm parts{};
  if (time == nullptr || ASN1_TIME_to_tm(time, &parts) != 1)
    return "?";
  std::array<char, 32> text{};
  std::strftime(text.data(), text.size(), "%Y-%m-%d %H:%M:%S UTC", &parts);
  return text.data();
}

// A store trusting the one certificate in `ca_path`, or null (and `problem`).
Store trust_store(const std::string& field, const std::string& ca_path, std::string& problem) {
  const Certificate ca = read_certificate(ca_path);
  if (!ca) {
    problem = "security." + field + ": " + ca_path + " is not a PEM certificate (" +
              openssl_reason() + ")";
    return nullptr;
  }
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca.get()) != 1) {
    problem = "security." + field + ": cannot use " + ca_path + " (" + openssl_reason() + ")";
    return nullptr;
  }
  return store;
}

std::string check_signed_document(X509_STORE* store, const std::string& field,
                                  const std::string& path) {
  const Bio in(BIO_new_file(path.c_str(), "r"));
  if (!in)
    return "security." + field + ": cannot read " + path;
  BIO* content_raw = nullptr;
  const std::unique_ptr<PKCS7, Pkcs7Free> document(SMIME_read_PKCS7(in.get(), &content_raw));
  const Bio content(content_raw);
  if (!document)
    return "security." + field + ": " + path + " is not an S/MIME signed document (" +
           openssl_reason() + ")";
  const Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(document.get(), nullptr, store, content.get(), out.get(), PKCS7_TEXT) != 1) {
    return "security." + field + ": " + path +
           " is not signed by security.permissions_ca's authority (" + openssl_reason() + ")";
  }
  return {};
}

// `issuer`: the identity authority's certificate, from the chain that
// verified `certificate` (identity_ca is not read a second time).
std::string check_revocation_list(const SecurityFiles& files, X509* certificate, X509* issuer) {
  const std::string where = "security.identity_crl: " + files.identity_crl;
  const auto list = read_revocation_list(files.identity_crl);
  if (!list)
    return where + " is not a PEM revocation list (" + openssl_reason() + ")";
  EVP_PKEY* ca_key = issuer != nullptr ? X509_get0_pubkey(issuer) : nullptr;
  if (ca_key == nullptr || X509_CRL_verify(list.get(), ca_key) != 1) {
    ERR_clear_error();
    return where + " is not signed by security.identity_ca's authority";
  }
  const ASN1_TIME* next_update = X509_CRL_get0_nextUpdate(list.get());
  if (next_update != nullptr && X509_cmp_current_time(next_update) <= 0) {
    return where + " has expired (next update " + asn1_time_text(next_update) +
           "): every identity is refused until the authority issues it again "
           "(make-swarm-security.sh crl)";
  }
  X509_REVOKED* entry = nullptr;
  if (X509_CRL_get0_by_cert(list.get(), &entry, certificate) == 1) {
    return "security.certificate: " + files.certificate + " is revoked by " + files.identity_crl +
           " (since " + asn1_time_text(X509_REVOKED_get0_revocationDate(entry)) + ")";
  }
  return {};
}

}  // namespace

std::string security_expiry_warnings(const SecurityFiles& files, int days) {
  if (!files.enabled())
    return {};
  // Not const: X509_cmp_time takes a pointer to non-const.
  std::time_t horizon = std::time(nullptr) + static_cast<std::time_t>(days) * 86'400;
  // Whole days from now to `when` (0 on the day itself).
  const auto days_left = [](const ASN1_TIME* when) {
    int day = 0;
    int second = 0;
    return ASN1_TIME_diff(&day, &second, nullptr, when) == 1 ? day : 0;
  };
  std::string warnings;
  const auto warn = [&warnings](const std::string& line) {
    if (!warnings.empty())
      warnings.append("\n");
    warnings.append(line);
  };
  if (const Certificate certificate = read_certificate(files.certificate)) {
    const ASN1_TIME* not_after = X509_get0_notAfter(certificate.get());
    if (X509_cmp_current_time(not_after) > 0 && X509_cmp_time(not_after, &horizon) < 0) {
      warn("security.certificate: " + files.certificate + " expires on " +
           asn1_time_text(not_after) + " (in " + std::to_string(days_left(not_after)) +
           " days): make this robot a new identity before then (make-swarm-security.sh robot)");
    }
  }
  if (!files.identity_crl.empty()) {
    const auto list = read_revocation_list(files.identity_crl);
    const ASN1_TIME* next_update = list ? X509_CRL_get0_nextUpdate(list.get()) : nullptr;
    if (next_update != nullptr && X509_cmp_current_time(next_update) > 0 &&
        X509_cmp_time(next_update, &horizon) < 0) {
      warn("security.identity_crl: " + files.identity_crl + " must be issued again before " +
           asn1_time_text(next_update) + " (in " + std::to_string(days_left(next_update)) +
           " days; make-swarm-security.sh crl): past then every identity is refused");
    }
  }
  ERR_clear_error();
  return warnings;
}

std::string check_security_files(const SecurityFiles& files) {
  if (!files.enabled())
    return {};
  if (std::string problem = validate(files); !problem.empty())
    return problem;
  ERR_clear_error();
  std::string problem;

  // The identity: issued by the identity authority, valid now.
  const Store identity_store = trust_store("identity_ca", files.identity_ca, problem);
  if (!identity_store)
    return problem;
  const Certificate certificate = read_certificate(files.certificate);
  if (!certificate) {
    return "security.certificate: " + files.certificate + " is not a PEM certificate (" +
           openssl_reason() + ")";
  }
  const std::unique_ptr<X509_STORE_CTX, StoreContextFree> context(X509_STORE_CTX_new());
  if (!context ||
      X509_STORE_CTX_init(context.get(), identity_store.get(), certificate.get(), nullptr) != 1)
    return "security.certificate: cannot check " + files.certificate + " (" + openssl_reason() +
           ")";
  if (X509_verify_cert(context.get()) != 1) {
    const int error = X509_STORE_CTX_get_error(context.get());
    std::string reason =
        "security.certificate: " + files.certificate + ": " + X509_verify_cert_error_string(error);
    if (error == X509_V_ERR_CERT_HAS_EXPIRED)
      reason += " (not after " + asn1_time_text(X509_get0_notAfter(certificate.get())) + ")";
    else if (error == X509_V_ERR_CERT_NOT_YET_VALID)
      reason += " (not before " + asn1_time_text(X509_get0_notBefore(certificate.get())) + ")";
    else if (error == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY)
      reason += " (it is not issued by security.identity_ca's authority)";
    ERR_clear_error();
    return reason;
  }

  // The revocation list: identity_ca's, not expired, not revoking us (the
  // plugins would refuse this identity, or every identity, otherwise).
  if (!files.identity_crl.empty()) {
    // The chain is the certificate, then its issuer (identity_ca).
    STACK_OF(X509)* chain = X509_STORE_CTX_get0_chain(context.get());
    X509* issuer = chain != nullptr && sk_X509_num(chain) >= 2 ? sk_X509_value(chain, 1) : nullptr;
    if (std::string bad = check_revocation_list(files, certificate.get(), issuer); !bad.empty())
      return bad;
  }

  // The private key: readable and the certificate's.
  {
    const Bio in(BIO_new_file(files.private_key.c_str(), "r"));
    const std::unique_ptr<EVP_PKEY, KeyFree> key(
        in ? PEM_read_bio_PrivateKey(in.get(), nullptr, nullptr, nullptr) : nullptr);
    if (!key) {
      return "security.private_key: " + files.private_key +
             " is not an unencrypted PEM private key (" + openssl_reason() + ")";
    }
    if (X509_check_private_key(certificate.get(), key.get()) != 1) {
      ERR_clear_error();
      return "security.private_key: " + files.private_key + " is not the key of " +
             files.certificate;
    }
  }

  // The documents: signed by the permissions authority.
  const Store permissions_store = trust_store("permissions_ca", files.permissions_ca, problem);
  if (!permissions_store)
    return problem;
  if (std::string bad =
          check_signed_document(permissions_store.get(), "governance", files.governance);
      !bad.empty())
    return bad;
  return check_signed_document(permissions_store.get(), "permissions", files.permissions);
}

}  // namespace swarm::transport
