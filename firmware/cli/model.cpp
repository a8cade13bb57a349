// SPDX-License-Identifier: Apache-2.0
// `pirouette model inspect|verify|sign|keygen|install|slots`: the model image
// on the command line (docs/model-image.md).

#include "pirouette/model/model.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <sodium.h>

#include "pirouette/image/image.h"
#include "pirouette/image/mapping.h"
#include "pirouette/image/slots.h"
#include "pirouette/model/schema.h"

#include "cli/command.h"
#include "roots/model_trial.h"

using namespace pirouette;

namespace {

void usage(FILE *out)
{
	fprintf(out,
		"usage: pirouette model <action> ...\n"
		"  inspect <image> [--json]                 dimensions, sections, hashes\n"
		"  verify  <image> [--pubkey K] [limits]    exit 0 if the tracker would load it, else 1 + reason\n"
		"  sign    <image> --key SECRET [--pubkey K] [-o OUT]\n"
		"                                           add/replace the Ed25519 signature (in place by default)\n"
		"  keygen  <prefix>                         write <prefix>.pub and <prefix>.key (hex, key 0600)\n"
		"  install <image> --slot-a A --slot-b B [--pubkey K]\n"
		"                                           write into the inactive A/B slot, atomically\n"
		"  slots   --slot-a A --slot-b B [--pubkey K]  which slot the tracker would use, and why\n"
		"  example <out> [--key SECRET]             write a tiny valid UNTRAINED model (tests, demos)\n"
		"K / SECRET: a key file written by keygen, or the hex key itself.\n"
		"limits: --max-particles N --max-pseudo-points N (as the rig config would lower them)\n");
}

std::string hex(const uint8_t *p, size_t n)
{
	static const char *d = "0123456789abcdef";
	std::string s;
	for (size_t i = 0; i < n; ++i) {
		s += d[p[i] >> 4];
		s += d[p[i] & 15];
	}
	return s;
}

std::string idText(uint32_t id)
{
	std::string s;
	for (int i = 0; i < 4; ++i) {
		char c = char((id >> (8 * i)) & 0xff);
		s += (c >= 0x20 && c < 0x7f) ? c : '?';
	}
	return s;
}

std::string jsonEscape(const char *s)
{
	std::string o;
	for (; *s; ++s) {
		if (*s == '"' || *s == '\\') {
			o += '\\';
			o += *s;
		} else if (uint8_t(*s) < 0x20) {
			char b[8];
			snprintf(b, sizeof(b), "\\u%04x", *s);
			o += b;
		} else {
			o += *s;
		}
	}
	return o;
}

// A key argument: a file holding hex, or the hex itself.
bool readKey(const char *arg, uint8_t *out, size_t size, const char *what)
{
	std::string text = arg;
	if (FILE *f = fopen(arg, "r")) {
		char buf[512] = {};
		size_t n = fread(buf, 1, sizeof(buf) - 1, f);
		fclose(f);
		text.assign(buf, n);
	}
	if (!image::parseHexKey(text.c_str(), out, size)) {
		fprintf(stderr, "pirouette model: %s '%s': expected a file or %zu hex characters\n", what, arg,
			size * 2);
		return false;
	}
	return true;
}

struct Args {
	const char *image = nullptr;
	const char *slotA = nullptr, *slotB = nullptr;
	const char *pubkey = nullptr, *key = nullptr, *out = nullptr;
	bool json = false;
	model::ModelLimits limits = model::kCompiledLimits;
};

bool parseArgs(int argc, char **argv, Args &a)
{
	for (int i = 2; i < argc; ++i) {
		const std::string s = argv[i];
		auto value = [&](const char *&dst) {
			if (i + 1 >= argc) {
				fprintf(stderr, "pirouette model: %s needs a value\n", s.c_str());
				return false;
			}
			dst = argv[++i];
			return true;
		};
		// A limit only lowers the compiled maximum: the tracker's buffers
		// are sized for that.
		auto number = [&](uint32_t &dst, uint32_t max) {
			const char *v = nullptr;
			if (!value(v))
				return false;
			char *end = nullptr;
			errno = 0;
			unsigned long n = strtoul(v, &end, 10);
			if (!*v || *v == '-' || *end || errno == ERANGE || n < 1 || n > max) {
				fprintf(stderr,
					"pirouette model: %s: expected a count in [1, %u] (the compiled maximum), got '%s'\n",
					s.c_str(), max, v);
				return false;
			}
			dst = uint32_t(n);
			return true;
		};
		bool ok = true;
		if (s == "--json")
			a.json = true;
		else if (s == "--slot-a")
			ok = value(a.slotA);
		else if (s == "--slot-b")
			ok = value(a.slotB);
		else if (s == "--pubkey")
			ok = value(a.pubkey);
		else if (s == "--key")
			ok = value(a.key);
		else if (s == "-o" || s == "--output")
			ok = value(a.out);
		else if (s == "--max-particles")
			ok = number(a.limits.maxParticles, model::kCompiledLimits.maxParticles);
		else if (s == "--max-pseudo-points")
			ok = number(a.limits.maxPseudoPoints, model::kCompiledLimits.maxPseudoPoints);
		else if (s[0] == '-') {
			fprintf(stderr, "pirouette model: unknown option %s\n", s.c_str());
			return false;
		} else if (!a.image)
			a.image = argv[i];
		else {
			fprintf(stderr, "pirouette model: unexpected argument %s\n", s.c_str());
			return false;
		}
		if (!ok)
			return false;
	}
	return true;
}

int inspect(const Args &a)
{
	image::Mapping m;
	image::Diagnostic why;
	if (!m.open(a.image, &why)) {
		fprintf(stderr, "pirouette model inspect: %s\n", why.message());
		return 1;
	}
	image::VerifyOptions vo;
	vo.allowTrailingBytes = m.isBlockDevice();
	image::ImageView img;
	if (!image::verifyImage(m.bytes(), vo, img, &why)) {
		if (a.json)
			printf("{\"path\": \"%s\", \"valid\": false, \"error\": \"%s\"}\n", jsonEscape(a.image).c_str(),
			       jsonEscape(why.message()).c_str());
		else
			fprintf(stderr, "pirouette model inspect: %s: %s\n", a.image, why.message());
		return 1;
	}
	model::LoadOptions lo;
	lo.allowTrailingBytes = vo.allowTrailingBytes;
	lo.limits = a.limits;
	model::ModelView v;
	image::Diagnostic schemaWhy;
	const bool schemaOk = model::parseModel(m.bytes(), lo, v, &schemaWhy).isOk();
	const image::ImageHeader &h = img.header();
	static const char *dimNames[model::kDimUsed] = { "q",
							 "M",
							 "D",
							 "K",
							 "Q",
							 "dofs",
							 "segments",
							 "eval_joints",
							 "blobs",
							 "particles",
							 "vlmm_max_memory",
							 "defaults" };
	const std::string sha = hex(img.digest(), 32), src = hex(h.sourceHash, 32);
	if (a.json) {
		printf("{\n  \"path\": \"%s\",\n  \"valid\": %s,\n", jsonEscape(a.image).c_str(),
		       schemaOk ? "true" : "false");
		if (!schemaOk)
			printf("  \"error\": \"%s\",\n", jsonEscape(schemaWhy.message()).c_str());
		printf("  \"format_version\": %u,\n  \"schema\": \"%s\",\n  \"schema_version\": %u,\n", h.formatVersion,
		       idText(h.schemaId).c_str(), h.schemaVersion);
		printf("  \"producer_version\": \"%u.%u.%u\",\n  \"created_unix\": %" PRIu64 ",\n",
		       h.producerVersion >> 16, (h.producerVersion >> 8) & 0xff, h.producerVersion & 0xff,
		       h.createdUnixSeconds);
		printf("  \"image_size\": %" PRIu64 ",\n  \"payload_size\": %" PRIu64 ",\n", h.imageSize,
		       h.payloadSize);
		printf("  \"sha256\": \"%s\",\n  \"source_hash\": \"%s\",\n  \"signed\": %s,\n", sha.c_str(),
		       src.c_str(), img.isSigned() ? "true" : "false");
		printf("  \"dims\": {");
		for (uint32_t i = 0; i < model::kDimUsed; ++i)
			printf("%s\"%s\": %u", i ? ", " : "", dimNames[i], h.dims[i]);
		printf("},\n  \"sections\": [\n");
		for (size_t i = 0; i < img.sections().size(); ++i) {
			const image::SectionEntry &e = img.sections()[i];
			printf("    {\"id\": \"%s\", \"type\": %u, \"rows\": %u, \"cols\": %u, \"offset\": %" PRIu64
			       ", \"size\": %" PRIu64 ", \"crc32c\": \"%08x\"}%s\n",
			       idText(e.id).c_str(), e.elemType, e.rows, e.cols, e.offset, e.size, e.crc32c,
			       i + 1 < img.sections().size() ? "," : "");
		}
		printf("  ]");
		if (schemaOk) {
			printf(",\n  \"kernel\": {\"alpha_rbf\": %.9g, \"gamma\": %.9g, \"alpha_bias\": %.9g, \"beta\": %.9g},\n",
			       double(v.kernel().alphaRbf), double(v.kernel().gamma), double(v.kernel().alphaBias),
			       double(v.kernel().beta));
			printf("  \"defaults\": {");
			for (size_t i = 0; i < v.defaults().size(); ++i)
				printf("%s\"%s\": %.9g", i ? ", " : "", jsonEscape(v.defaults()[i].key).c_str(),
				       double(v.defaults()[i].value));
			printf("}");
		}
		printf("\n}\n");
		return schemaOk ? 0 : 1;
	}
	printf("%s: Pirouette image format v%u, schema %s v%u, %" PRIu64 " bytes%s\n", a.image, h.formatVersion,
	       idText(h.schemaId).c_str(), h.schemaVersion, h.imageSize, img.isSigned() ? ", signed" : ", unsigned");
	printf("  producer %u.%u.%u, created %" PRIu64 " (unix s)\n", h.producerVersion >> 16,
	       (h.producerVersion >> 8) & 0xff, h.producerVersion & 0xff, h.createdUnixSeconds);
	printf("  sha256      %s\n  source hash %s\n  dims       ", sha.c_str(), src.c_str());
	for (uint32_t i = 0; i < model::kDimUsed; ++i)
		printf(" %s=%u", dimNames[i], h.dims[i]);
	printf("\n  sections:\n");
	for (const image::SectionEntry &e : img.sections())
		printf("    %s  type %u  %6u x %-4u  offset %8" PRIu64 "  size %8" PRIu64 "  crc32c %08x\n",
		       idText(e.id).c_str(), e.elemType, e.rows, e.cols, e.offset, e.size, e.crc32c);
	if (schemaOk) {
		printf("  kernel: alpha_rbf %g gamma %g alpha_bias %g beta %g\n", double(v.kernel().alphaRbf),
		       double(v.kernel().gamma), double(v.kernel().alphaBias), double(v.kernel().beta));
		printf("  defaults:");
		for (const model::DefaultRecord &r : v.defaults())
			printf(" %s=%g", r.key, double(r.value));
		printf("\n  model: valid\n");
		return 0;
	}
	printf("  model: REFUSED: %s\n", schemaWhy.message());
	return 1;
}

int verify(const Args &a)
{
	uint8_t pk[image::kPublicKeySize];
	model::LoadOptions lo;
	lo.limits = a.limits;
	if (a.pubkey) {
		if (!readKey(a.pubkey, pk, sizeof(pk), "public key"))
			return 2;
		lo.publicKey = pk;
	}
	model::LoadedModel lm;
	image::Diagnostic why;
	if (!model::loadModel(a.image, lo, lm, &why)) {
		fprintf(stderr, "pirouette model verify: REFUSED: %s\n", why.message());
		return 1;
	}
	const model::ImageInfo &info = lm.view().info();
	printf("%s: ok (%s, sha256 %s)\n", a.image,
	       info.signatureChecked ? "signature verified"
	       : info.isSigned       ? "signed, no key given"
				     : "unsigned",
	       hex(info.imageSha256.data(), 32).c_str());
	return 0;
}

bool readFile(const char *path, image::ImageBuffer &out)
{
	image::Mapping m;
	image::Diagnostic why;
	if (!m.open(path, &why)) {
		fprintf(stderr, "pirouette model: %s\n", why.message());
		return false;
	}
	image::ImageView img;
	image::VerifyOptions vo;
	vo.allowTrailingBytes = m.isBlockDevice();
	if (!image::verifyImage(m.bytes(), vo, img, &why)) {
		fprintf(stderr, "pirouette model: %s: %s\n", path, why.message());
		return false;
	}
	out.assign(img.image().begin(), img.image().end());
	return true;
}

int sign(const Args &a)
{
	if (!a.key) {
		fprintf(stderr, "pirouette model sign: --key SECRET is required\n");
		return 2;
	}
	uint8_t sk[image::kSecretKeySize];
	if (!readKey(a.key, sk, sizeof(sk), "secret key"))
		return 2;
	uint8_t derived[image::kPublicKeySize];
	if (!image::secretKeyConsistent(sk, derived)) {
		fprintf(stderr,
			"pirouette model sign: secret key '%s': its public half does not match its seed (not a key pair "
			"written by keygen); nothing signed\n",
			a.key);
		return 1;
	}
	if (a.pubkey) {
		uint8_t pk[image::kPublicKeySize];
		if (!readKey(a.pubkey, pk, sizeof(pk), "public key"))
			return 2;
		if (sodium_memcmp(pk, derived, sizeof(pk)) != 0) {
			fprintf(stderr,
				"pirouette model sign: --key %s and --pubkey %s are not one key pair: the box would refuse "
				"the signature; nothing signed\n",
				a.key, a.pubkey);
			return 1;
		}
	}
	image::ImageBuffer in, out;
	if (!readFile(a.image, in))
		return 1;
	image::Diagnostic why;
	if (!image::resignImage(in, sk, out, &why)) {
		fprintf(stderr, "pirouette model sign: %s: %s\n", a.image, why.message());
		return 1;
	}
	sodium_memzero(sk, sizeof(sk));
	const char *dst = a.out ? a.out : a.image;
	if (!image::writeFileAtomic(dst, out, image::systemFileIo(), &why)) {
		fprintf(stderr, "pirouette model sign: %s\n", why.message());
		return 1;
	}
	printf("%s: signed (sha256 %s)\n", dst, hex(image::sha256(out.data(), out.size() - 96).data(), 32).c_str());
	return 0;
}

bool writeNew(const std::string &path, const std::string &text, mode_t mode)
{
	int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
	if (fd < 0) {
		fprintf(stderr, "pirouette model keygen: %s: %s (not overwritten)\n", path.c_str(), strerror(errno));
		return false;
	}
	bool ok = write(fd, text.data(), text.size()) == ssize_t(text.size()) && fsync(fd) == 0;
	ok = close(fd) == 0 && ok;
	if (!ok) {
		fprintf(stderr, "pirouette model keygen: %s: write failed\n", path.c_str());
		unlink(path.c_str());
	}
	return ok;
}

int keygen(const Args &a)
{
	uint8_t pk[image::kPublicKeySize], sk[image::kSecretKeySize];
	image::generateKeyPair(pk, sk);
	const std::string prefix = a.image;
	const std::string skHex = hex(sk, sizeof(sk)) + "\n";
	sodium_memzero(sk, sizeof(sk));
	if (!writeNew(prefix + ".key", skHex, 0600))
		return 1;
	if (!writeNew(prefix + ".pub", hex(pk, sizeof(pk)) + "\n", 0644)) {
		unlink((prefix + ".key").c_str());
		return 1;
	}
	printf("%s.pub  %s\n%s.key  (secret; keep it off the box)\n", prefix.c_str(), hex(pk, sizeof(pk)).c_str(),
	       prefix.c_str());
	return 0;
}

int slots(const Args &a, bool install)
{
	if (!a.slotA || !a.slotB) {
		fprintf(stderr, "pirouette model: --slot-a and --slot-b are required\n");
		return 2;
	}
	if (image::sameSlotFile(a.slotA, a.slotB)) {
		fprintf(stderr, "pirouette model: --slot-a %s and --slot-b %s name the same file: A/B needs two\n",
			a.slotA, a.slotB);
		return 2;
	}
	uint8_t pk[image::kPublicKeySize];
	model::LoadOptions lo;
	lo.limits = a.limits;
	if (a.pubkey) {
		if (!readKey(a.pubkey, pk, sizeof(pk), "public key"))
			return 2;
		lo.publicKey = pk;
	}
	if (install) {
		image::ImageBuffer img;
		if (!readFile(a.image, img))
			return 1;
		int slot = -1;
		image::Diagnostic why;
		if (!image::installImage(img, a.slotA, a.slotB, model::slotValidator(lo), &slot, image::systemFileIo(),
					 &why)) {
			fprintf(stderr, "pirouette model install: %s\n", why.message());
			return 1;
		}
		printf("installed %s into slot %s (%s)\n", a.image, slot == 0 ? "A" : "B",
		       slot == 0 ? a.slotA : a.slotB);
		// On trial until the firmware confirms it (tracker.trial_frames good
		// frame sets); a trial run that never confirms makes the next start
		// fall back to the other slot (roots/model_trial.h).
		std::string err;
		if (!firmware::writeTrialMark(slot == 0 ? a.slotA : a.slotB, firmware::TrialMark::Installed, &err)) {
			fprintf(stderr,
				"pirouette model install: the image is installed but not marked for trial: %s\n",
				err.c_str());
			return 1;
		}
		printf("slot %s is on trial: the firmware confirms it after tracker.trial_frames good frame sets, and "
		       "falls back to the other slot if it fails to load or start\n",
		       slot == 0 ? "A" : "B");
	}
	model::LoadedModel lm;
	image::SlotReport rep;
	const bool ok = model::loadModelFromSlots(a.slotA, a.slotB, lo, lm, &rep).isOk();
	if (a.json)
		printf("{\"active\": %s, \"reason\": \"%s\", \"a\": {\"valid\": %s, \"created_unix\": %" PRIu64
		       ", \"error\": \"%s\"}, \"b\": {\"valid\": %s, \"created_unix\": %" PRIu64
		       ", \"error\": \"%s\"}}\n",
		       rep.active < 0    ? "null"
		       : rep.active == 0 ? "\"A\""
					 : "\"B\"",
		       jsonEscape(rep.reason).c_str(), rep.slot[0].valid ? "true" : "false",
		       rep.slot[0].createdUnixSeconds,
		       rep.slot[0].valid ? "" : jsonEscape(rep.slot[0].why.message()).c_str(),
		       rep.slot[1].valid ? "true" : "false", rep.slot[1].createdUnixSeconds,
		       rep.slot[1].valid ? "" : jsonEscape(rep.slot[1].why.message()).c_str());
	else {
		printf("%s\n", rep.reason);
		const char *paths[2] = { a.slotA, a.slotB };
		for (int i = 0; i < 2; ++i) {
			const firmware::TrialMark m = firmware::readTrialMark(paths[i]);
			if (m != firmware::TrialMark::None)
				printf("slot %c on trial: %s\n", 'A' + i,
				       m == firmware::TrialMark::Installed
					       ? "installed, not yet confirmed by a run"
					       : "a run started it and has not confirmed it (the next start rejects it)");
		}
	}
	return ok ? 0 : 1;
}

int example(const Args &a)
{
	model::WriteOptions o;
	uint8_t sk[image::kSecretKeySize];
	if (a.key) {
		if (!readKey(a.key, sk, sizeof(sk), "secret key"))
			return 2;
		o.secretKey = sk;
	}
	image::Diagnostic why;
	if (!model::writeModelImage(model::exampleModel(), a.image, o, &why)) {
		fprintf(stderr, "pirouette model example: %s: %s\n", a.image, why.message());
		return 1;
	}
	printf("%s: example model written (untrained)\n", a.image);
	return 0;
}

int run(int argc, char **argv)
{
	if (argc < 2 || cli::wantsHelp(argc, argv, 1)) {
		usage(argc < 2 ? stderr : stdout);
		return argc < 2 ? 2 : 0;
	}
	const std::string action = argv[1];
	Args a;
	if (!parseArgs(argc, argv, a))
		return 2; // parseArgs printed the line

	const bool needsImage = action != "slots";
	if (needsImage && !a.image) {
		fprintf(stderr, "pirouette model %s: missing %s\n", action.c_str(),
			action == "keygen" ? "<prefix>" : "<image>");
		return 2;
	}
	if (action == "inspect")
		return inspect(a);
	if (action == "verify")
		return verify(a);
	if (action == "sign")
		return sign(a);
	if (action == "keygen")
		return keygen(a);
	if (action == "install")
		return slots(a, true);
	if (action == "slots")
		return slots(a, false);
	if (action == "example")
		return example(a);
	fprintf(stderr, "pirouette model: unknown action '%s'\n", action.c_str());
	return 2;
}

const cli::Subcommand kSubs[] = { { "inspect" }, { "verify" }, { "sign" },    { "keygen" },
				  { "install" }, { "slots" },  { "example" }, { nullptr } };
const cli::Registrar kReg{ { "model", "model image: inspect|verify|sign|keygen|install|slots", run, kSubs } };

} // namespace
