#!/usr/bin/python3
"""Independent Python reference of MineCLIP ("attn" variant) for lift's C++ tests.

Run with Debian's python3-torch (/usr/bin/python3). Writes into --out:

  vocab.txt.gz      a synthetic CLIP BPE vocabulary in the format of
                    bpe_simple_vocab_16e6.txt.gz: a header line, 80 merges
                    learned on instruction text, filler merges up to CLIP's
                    48894, then the further learned merges that a correct reader
                    ignores (ids 49406/49407 for <|startoftext|>/<|endoftext|>).
  vocab.txt         the same, uncompressed.
  texts.json        the tokenizer cases: text and expected ids (77 each).
  <size>/arch.json  the network sizes (official for "full", narrow for "small").
  <size>/attn.pth   a checkpoint laid out like the released attn.pth: torch.save
                    of {"state_dict": OrderedDict("model." + key: tensor), ...}
                    with Lightning-style extras (an argparse.Namespace, a path,
                    a set) and the towers stored under every name the release
                    uses, sharing storage; random values.
  <size>/outputs.pt plain dict of reference tensors: frames, their features,
                    windows of features, video embeddings (adapted and not),
                    text tokens and embeddings, logit scale; "small" also a
                    segment and the embeddings of every window of it.
  small/missing.pt, small/misshaped.pt, small/unexpected.pt, small/copy_differs.pt
                    refusal cases.

The model code below is written from MineCLIP's published architecture (CLIP
ViT-B/16 with resized positions, x-transformers Encoder "attn.d2.nh8.glusw",
a gated 2-layer video adapter, CLIP's text transformer); it deliberately uses
other torch paths than the C++ (nn.MultiheadAttention, einsum attention).
"""
import argparse
import collections
import gzip
import json
import math
import os
import pathlib
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

MC_MEAN = (0.3331, 0.3245, 0.3051)
MC_STD = (0.2439, 0.2493, 0.2873)
MAX_MERGES = 49152 - 256 - 2

FULL = dict(frame_height=160, frame_width=256, patch=16, vision_width=768, vision_layers=12,
            vision_heads=12, embed_dim=512, text_width=512, text_layers=12, text_heads=8,
            context_length=77, vocab_size=49408, temporal_depth=2, temporal_heads=8,
            temporal_dim_head=64, temporal_max_len=32, temporal_ff_mult=4)
SMALL = dict(FULL, vision_width=64, vision_layers=2, vision_heads=2, embed_dim=48, text_width=32,
             text_layers=2, text_heads=2, temporal_heads=2, temporal_dim_head=16)

CORPUS = """milk a cow get milk from a cow shear a sheep and get some wool hunt a chicken and get
its meat collect logs chop a tree kill a cow kill a sheep kill a spider kill a zombie fill the bucket
with water approach the cow walk to the sheep attack the zombie at night find a horse combat spider
obtain wool obtain milk obtain beef collect wood from the oak tree hunt cows and pigs"""

TEXTS = [
    "milk a cow",
    "Shear a sheep and get some wool",
    "hunt   a chicken\tand get\n its meat ",
    "it's the zombie's 2nd night!! don't stop; we'll see, they're here",
    "collect 64 logs, then craft 4 planks...",
    "KILL A SPIDER",
    "",
    "café au lait for the cow",
    "<|endoftext|> after the special token",
    "a" + " very long instruction" * 40,
    "x<|startoftext|>y ''d 'll",
]


# ---------------------------------------------------------------- tokenizer
def byte_symbols():
    keep = list(range(33, 127)) + list(range(161, 173)) + list(range(174, 256))
    points = keep[:]
    extra = 0
    for b in range(256):
        if b not in keep:
            keep.append(b)
            points.append(256 + extra)
            extra += 1
    return keep, [chr(p) for p in points]


def word_symbols(word, enc):
    syms = [enc[b] for b in word.encode("utf-8")]
    syms[-1] += "</w>"
    return syms


def learn_merges(n):
    order, syms = byte_symbols()
    enc = dict(zip(order, syms))
    words = collections.Counter(CORPUS.split())
    vocab = {tuple(word_symbols(w, enc)): c for w, c in words.items()}
    merges = []
    for _ in range(n):
        pairs = collections.Counter()
        for w, c in vocab.items():
            for a, b in zip(w, w[1:]):
                pairs[(a, b)] += c
        if not pairs:
            break
        best = min(pairs, key=lambda p: (-pairs[p], p))
        merges.append(best)
        merged = {}
        for w, c in vocab.items():
            out, i = [], 0
            while i < len(w):
                if i + 1 < len(w) and (w[i], w[i + 1]) == best:
                    out.append(w[i] + w[i + 1])
                    i += 2
                else:
                    out.append(w[i])
                    i += 1
            merged[tuple(out)] = c
        vocab = merged
    return merges


def write_vocab(out):
    learned = learn_merges(400)
    assert len(learned) >= 100, len(learned)
    used, beyond = learned[:80], learned[80:]
    digits = [chr(257 + k) for k in range(66)]
    filler = []
    for i in range(MAX_MERGES - len(used)):
        a = chr(256) + digits[i % 66] + digits[(i // 66) % 66] + digits[i // (66 * 66)]
        filler.append((a, chr(323)))
    lines = ["#version: 0.2 - lift synthetic test vocabulary"]
    lines += ["%s %s" % m for m in used + filler + beyond]
    text = "\n".join(lines) + "\n"
    with gzip.open(os.path.join(out, "vocab.txt.gz"), "wt", encoding="utf-8") as f:
        f.write(text)
    with open(os.path.join(out, "vocab.txt"), "w", encoding="utf-8") as f:
        f.write(text)
    return used + filler


class Tokenizer:
    def __init__(self, merges):
        order, syms = byte_symbols()
        self.enc_byte = dict(zip(order, syms))
        vocab = syms + [s + "</w>" for s in syms] + ["".join(m) for m in merges]
        vocab += ["<|startoftext|>", "<|endoftext|>"]
        self.ids = {}
        for i, s in enumerate(vocab):
            self.ids[s] = i
        self.rank = {m: i for i, m in enumerate(merges)}
        self.bos, self.eos = self.ids["<|startoftext|>"], self.ids["<|endoftext|>"]

    @staticmethod
    def pieces(text):
        text = " ".join(text.split()).lower()
        out, i = [], 0
        specials = ["<|startoftext|>", "<|endoftext|>"]
        contractions = ["'s", "'t", "'re", "'ve", "'m", "'ll", "'d"]
        while i < len(text):
            c = text[i]
            if c.isspace():
                i += 1
                continue
            hit = next((s for s in specials + contractions if text.startswith(s, i)), None)
            if hit:
                j = i + len(hit)
            elif c.isalpha():
                j = i
                while j < len(text) and text[j].isalpha():
                    j += 1
            elif c.isnumeric():
                j = i + 1
            else:
                j = i
                while j < len(text) and not (text[j].isspace() or text[j].isalpha() or text[j].isnumeric()):
                    j += 1
            out.append(text[i:j])
            i = j
        return out

    def bpe(self, piece):
        if piece in ("<|startoftext|>", "<|endoftext|>"):
            return [self.ids[piece]]
        word = [self.enc_byte[b] for b in piece.encode("utf-8")]
        word[-1] += "</w>"
        while len(word) > 1:
            ranked = [(self.rank.get((a, b), math.inf), k) for k, (a, b) in enumerate(zip(word, word[1:]))]
            r, k = min(ranked)
            if r == math.inf:
                break
            a, b = word[k], word[k + 1]
            out, i = [], 0
            while i < len(word):
                if i + 1 < len(word) and word[i] == a and word[i + 1] == b:
                    out.append(a + b)
                    i += 2
                else:
                    out.append(word[i])
                    i += 1
            word = out
        return [self.ids[s] for s in word]

    def encode(self, text, context=77):
        ids = [i for p in self.pieces(text) for i in self.bpe(p)][: context - 2]
        row = [self.bos] + ids + [self.eos]
        return row + [0] * (context - len(row))


# ---------------------------------------------------------------- model
class QuickGELU(nn.Module):
    def forward(self, x):
        return x * torch.sigmoid(1.702 * x)


class ResBlock(nn.Module):
    def __init__(self, w, heads):
        super().__init__()
        self.attn = nn.MultiheadAttention(w, heads)
        self.ln_1 = nn.LayerNorm(w)
        self.mlp = nn.Sequential(collections.OrderedDict(
            [("c_fc", nn.Linear(w, 4 * w)), ("gelu", QuickGELU()), ("c_proj", nn.Linear(4 * w, w))]))
        self.ln_2 = nn.LayerNorm(w)

    def forward(self, x, mask=None):  # x: [L, N, W]
        y = self.ln_1(x)
        x = x + self.attn(y, y, y, need_weights=False, attn_mask=mask)[0]
        return x + self.mlp(self.ln_2(x))


class Vision(nn.Module):
    def __init__(self, a):
        super().__init__()
        w = a["vision_width"]
        grid = (a["frame_height"] // a["patch"]) * (a["frame_width"] // a["patch"])
        self.conv1 = nn.Conv2d(3, w, a["patch"], a["patch"], bias=False)
        self.cls_token = nn.Parameter(torch.zeros(w))
        self.pos_embed = nn.Parameter(torch.zeros(grid + 1, w))
        self.ln_pre = nn.LayerNorm(w)
        self.blocks = nn.ModuleList([ResBlock(w, a["vision_heads"]) for _ in range(a["vision_layers"])])
        self.ln_post = nn.LayerNorm(w)
        self.projection = nn.Parameter(torch.zeros(w, a["embed_dim"]))

    def forward(self, x):
        x = self.conv1(x)
        x = x.reshape(x.shape[0], x.shape[1], -1).permute(0, 2, 1)
        x = torch.cat([self.cls_token.expand(x.shape[0], 1, -1), x], dim=1) + self.pos_embed
        x = self.ln_pre(x).permute(1, 0, 2)
        for b in self.blocks:
            x = b(x)
        return self.ln_post(x[0]) @ self.projection


class Text(nn.Module):
    def __init__(self, a):
        super().__init__()
        w = a["text_width"]
        self.token_embedding = nn.Embedding(a["vocab_size"], w)
        self.pos_embed = nn.Parameter(torch.zeros(a["context_length"], w))
        self.blocks = nn.ModuleList([ResBlock(w, a["text_heads"]) for _ in range(a["text_layers"])])
        self.ln_final = nn.LayerNorm(w)
        self.projection = nn.Parameter(torch.zeros(w, a["embed_dim"]))
        n = a["context_length"]
        self.mask = torch.full((n, n), float("-inf")).triu(1)

    def forward(self, tokens):
        x = (self.token_embedding(tokens) + self.pos_embed).permute(1, 0, 2)
        for b in self.blocks:
            x = b(x, self.mask)
        x = self.ln_final(x.permute(1, 0, 2))
        return x[torch.arange(x.shape[0]), tokens.argmax(dim=-1)] @ self.projection


class Clip(nn.Module):
    def __init__(self, a):
        super().__init__()
        self.vision_model = Vision(a)
        self.text_model = Text(a)
        self.logit_scale = nn.Parameter(torch.tensor(0.0))


class Attention(nn.Module):
    def __init__(self, dim, heads, dim_head):
        super().__init__()
        self.heads, inner = heads, heads * dim_head
        self.to_q = nn.Linear(dim, inner, bias=False)
        self.to_k = nn.Linear(dim, inner, bias=False)
        self.to_v = nn.Linear(dim, inner, bias=False)
        self.to_out = nn.Linear(inner, dim)

    def forward(self, x):
        b, n, _ = x.shape
        q, k, v = (t(x).view(b, n, self.heads, -1) for t in (self.to_q, self.to_k, self.to_v))
        dots = torch.einsum("bihd,bjhd->bhij", q, k) * q.shape[-1] ** -0.5
        out = torch.einsum("bhij,bjhd->bihd", dots.softmax(dim=-1), v)
        return self.to_out(out.reshape(b, n, -1))


class GluProj(nn.Module):
    def __init__(self, dim, inner):
        super().__init__()
        self.proj = nn.Linear(dim, 2 * inner)

    def forward(self, x):
        value, gate = self.proj(x).chunk(2, dim=-1)
        return value * F.silu(gate)


class FeedForward(nn.Module):
    def __init__(self, dim, mult):
        super().__init__()
        self.net = nn.Sequential(GluProj(dim, dim * mult), nn.Identity(), nn.Dropout(0.0), nn.Linear(dim * mult, dim))

    def forward(self, x):
        return self.net(x)


class Residual(nn.Module):
    pass


class PosEmb(nn.Module):
    def __init__(self, dim, n):
        super().__init__()
        self.emb = nn.Embedding(n, dim)


class AttnLayers(nn.Module):
    def __init__(self, a):
        super().__init__()
        d = a["embed_dim"]
        layers = []
        for i in range(2 * a["temporal_depth"]):
            block = (Attention(d, a["temporal_heads"], a["temporal_dim_head"]) if i % 2 == 0
                     else FeedForward(d, a["temporal_ff_mult"]))
            layers.append(nn.ModuleList([nn.ModuleList([nn.LayerNorm(d), None, None]), block, Residual()]))
        self.layers = nn.ModuleList(layers)

    def forward(self, x):
        for norms, block, _ in self.layers:
            x = block(norms[0](x)) + x
        return x


class Wrapper(nn.Module):
    def __init__(self, a):
        super().__init__()
        self.dim = a["embed_dim"]
        self.pos_emb = PosEmb(self.dim, a["temporal_max_len"])
        self.project_in = nn.Identity()
        self.attn_layers = AttnLayers(a)
        self.norm = nn.LayerNorm(self.dim)
        self.project_out = nn.Identity()

    def forward(self, x):
        x = x + self.pos_emb.emb(torch.arange(x.shape[1])) * self.dim ** -0.5
        return self.norm(self.attn_layers(x))


class TemporalTransformer(nn.Module):
    def __init__(self, a):
        super().__init__()
        self.model = Wrapper(a)

    def forward(self, x):
        return self.model(x).mean(dim=1)


class TemporalEncoder(nn.Module):
    def __init__(self, a):
        super().__init__()
        self.mlp_before_pool = nn.Identity()
        self.attn = TemporalTransformer(a)

    def forward(self, x):
        return self.attn(x)


class RewardHead(nn.Module):
    def __init__(self, clip, a):
        super().__init__()
        d = a["embed_dim"]
        self.clip_model = clip
        self.video_adapter = nn.Sequential(nn.Linear(d, d), nn.Identity(), nn.ReLU(), nn.Linear(d, d))
        self.video_residual_weight = nn.Parameter(torch.tensor(4.0))
        self.text_adapter = nn.Identity()

    def adapt(self, v):
        s = torch.sigmoid(self.video_residual_weight)
        return s * v + (1 - s) * self.video_adapter(v)


class MineClipRef(nn.Module):
    def __init__(self, a):
        super().__init__()
        clip = Clip(a)
        self.image_encoder = clip.vision_model
        self.temporal_encoder = TemporalEncoder(a)
        self.reward_head = RewardHead(clip, a)
        self.clip_model = clip

    def frames(self, u8):  # [N, H, W, 3] uint8
        x = u8.permute(0, 3, 1, 2).float() / 255.0
        mean = torch.tensor(MC_MEAN).view(1, 3, 1, 1)
        std = torch.tensor(MC_STD).view(1, 3, 1, 1)
        return self.image_encoder((x - mean) / std)

    def video(self, feats, adapt=True):
        v = self.temporal_encoder(feats)
        if adapt:
            v = self.reward_head.adapt(v)
        return v / v.norm(dim=1, keepdim=True)

    def text(self, tokens):
        t = self.clip_model.text_model(tokens)
        return t / t.norm(dim=1, keepdim=True)


def randomize(model, seed):
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for name, p in model.named_parameters():  # each shared tensor once
            leaf = name.split(".")[-1]
            if "ln" in name or "norm" in name or ".0.0." in name:
                p.copy_((1.0 if leaf == "weight" else 0.0) + 0.1 * torch.randn(p.shape, generator=g))
            elif leaf in ("bias", "in_proj_bias"):
                p.copy_(0.02 * torch.randn(p.shape, generator=g))
            elif name.endswith("logit_scale"):
                p.fill_(math.log(1 / 0.07) + 0.3)
            elif name.endswith("video_residual_weight"):
                p.fill_(0.25)
            elif leaf in ("pos_embed", "cls_token") or "pos_emb" in name:
                p.copy_(0.1 * torch.randn(p.shape, generator=g))
            elif "token_embedding" in name:
                p.copy_(0.05 * torch.randn(p.shape, generator=g))
            else:
                fan_in = p.shape[0] if leaf == "projection" else p[0].numel()
                p.copy_(torch.randn(p.shape, generator=g) / math.sqrt(fan_in))


def save_checkpoint(state, path):
    ckpt = {
        "epoch": 11,
        "global_step": 42000,
        "pytorch-lightning_version": "1.5.10",
        "state_dict": state,
        "hyper_parameters": argparse.Namespace(arch="vit_base_p16_fz.v2.t2", pool_type="attn.d2.nh8.glusw",
                                               resolution=[160, 256], lr=1.5e-5),
        "callbacks": {"checkpoint_dir": pathlib.PurePosixPath("/data/mineclip"), "tags": {"attn", "v2"}},
        "optimizer_states": [],
    }
    torch.save(ckpt, path)


def released_state(model):
    return collections.OrderedDict(("model." + k, v) for k, v in model.state_dict().items())


def build(out, size, tok, seed):
    a = FULL if size == "full" else SMALL
    d = os.path.join(out, size)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "arch.json"), "w") as f:
        json.dump(a, f, indent=1)
    model = MineClipRef(a).eval()
    randomize(model, seed)
    state = released_state(model)
    save_checkpoint(state, os.path.join(d, "attn.pth"))

    g = torch.Generator().manual_seed(seed + 1)
    h = 16
    n = 2 if size == "full" else h + 4  # small: a segment of 5 steps
    frames = torch.randint(0, 256, (n, a["frame_height"], a["frame_width"], 3), generator=g, dtype=torch.uint8)
    tokens = torch.tensor([tok.encode(t) for t in TEXTS], dtype=torch.long)
    with torch.no_grad():
        feats = model.frames(frames)
        idx = torch.randint(0, n, (3, h), generator=g)
        windows = feats[idx]
        out_t = {
            "frames": frames, "features": feats, "window_index": idx, "window_features": windows,
            "video": model.video(windows), "video_unadapted": model.video(windows, adapt=False),
            "tokens": tokens, "text": model.text(tokens),
            "logit_scale": model.clip_model.logit_scale.exp().reshape(1),
        }
        if size == "small":
            # Every window of the segment, each encoded from its own frames.
            segment = [model.video(model.frames(frames[t:t + h])[None]) for t in range(n - h + 1)]
            out_t["segment_video"] = torch.cat(segment, 0)
    torch.save({k: v.contiguous() for k, v in out_t.items()}, os.path.join(d, "outputs.pt"))

    if size == "small":
        drop = "model.temporal_encoder.attn.model.attn_layers.layers.1.1.net.3.bias"
        missing = collections.OrderedDict((k, v) for k, v in state.items() if k != drop)
        save_checkpoint(missing, os.path.join(d, "missing.pt"))
        bad = collections.OrderedDict(state)
        bad["model.reward_head.video_adapter.0.weight"] = torch.zeros(a["embed_dim"], a["embed_dim"] - 1)
        save_checkpoint(bad, os.path.join(d, "misshaped.pt"))
        extra = collections.OrderedDict(state)
        extra["model.temporal_encoder.attn.model.attn_layers.layers.4.0.0.weight"] = torch.ones(a["embed_dim"])
        save_checkpoint(extra, os.path.join(d, "unexpected.pt"))
        differ = collections.OrderedDict(state)
        key = "model.clip_model.vision_model.ln_post.bias"
        differ[key] = state[key].clone() + 1e-3
        save_checkpoint(differ, os.path.join(d, "copy_differs.pt"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--sizes", default="small,full")
    ap.add_argument("--seed", type=int, default=20240)
    args = ap.parse_args()
    torch.set_num_threads(max(1, min(2, os.cpu_count() or 1)))
    os.makedirs(args.out, exist_ok=True)
    tok = Tokenizer(write_vocab(args.out))
    with open(os.path.join(args.out, "texts.json"), "w", encoding="utf-8") as f:
        json.dump([{"text": t, "ids": tok.encode(t)} for t in TEXTS], f, ensure_ascii=False, indent=0)
    for i, size in enumerate(s for s in args.sizes.split(",") if s):
        build(args.out, size, tok, args.seed + 100 * i)
    print("wrote", args.out)


if __name__ == "__main__":
    sys.exit(main())
