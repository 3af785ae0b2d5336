// The HTTP contract, proto/openapi.yaml, against the server (ctest api_contract, label lint):
// 1. it is a valid OpenAPI 3.1 document (@apidevtools/swagger-parser, a web_client devDependency);
// 2. the routes registered in server/ (every `.Get(`/`.Post(`/... with a literal pattern in any
//    .cpp under server/) and the documented (method, path) pairs are the same set, both ways;
// 3. a real stipple-server on 127.0.0.1 routes every documented pair, and answers every other
//    method on a documented path, and an undocumented path, as an unknown route.
// Run: node --test tests/contract/api_contract.test.mjs, with STIPPLE_SERVER (the stipple-server
// binary) for part 3. No workers are started: a route needs no job to be told from no route.
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { fileURLToPath } from 'node:url';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const spec = join(root, 'proto/openapi.yaml');
const require = createRequire(join(root, 'web_client/package.json'));
const SwaggerParser = require('@apidevtools/swagger-parser');

const METHODS = ['get', 'post', 'put', 'patch', 'delete'];
const SAMPLE_ID = '0123456789abcdef0123456789abcdef'; // a well-formed id no store holds

// [{method, template}] of the document, e.g. {method: 'get', template: '/v1/jobs/{id}'}.
async function documentedRoutes() {
  const api = await SwaggerParser.parse(spec);
  const out = [];
  for (const [template, item] of Object.entries(api.paths)) {
    for (const method of METHODS) if (item[method]) out.push({ method, template });
  }
  return out;
}

const SAMPLE_OBJECT = '0';
const SAMPLE_TILE = 'root.drc';
const SAMPLE_BLOCK = '1-0-0-0.drc'; // a refinement block (issue 13)
const concrete = (template) =>
  template.replaceAll('{id}', SAMPLE_ID).replaceAll('{object}', SAMPLE_OBJECT).replaceAll('{tile}', SAMPLE_TILE).replaceAll('{block}', SAMPLE_BLOCK);
const key = (r) => `${r.method.toUpperCase()} ${r.template}`;

// A route pattern of the server made concrete: groups of literal alternatives expand, an id group
// becomes SAMPLE_ID. Anything else is refused, so a new kind of pattern fails loudly here.
function expandPattern(pattern) {
  let paths = [''];
  const re = /\(([^()]*)\)|\\(.)|([^()\\]+)/g;
  for (const m of pattern.matchAll(re)) {
    let alternatives;
    if (m[1] !== undefined) {
      if (m[1] === '[0-9a-f]{32}') alternatives = [SAMPLE_ID];
      else if (m[1] === '[0-9]{1,6}') alternatives = [SAMPLE_OBJECT]; // a scene object's index
      else if (m[1] === '[A-Za-z0-9-]{1,80}\\.drc') alternatives = [SAMPLE_TILE]; // a tile's file
      else alternatives = m[1].split('|').map(unescapeLiteral);
    } else {
      alternatives = [m[2] ?? unescapeLiteral(m[3])];
    }
    paths = paths.flatMap((p) => alternatives.map((a) => p + a));
  }
  return paths;
}

function unescapeLiteral(s) {
  const literal = s.replace(/\\(.)/g, '$1');
  if (/[[\]{}*+?^$|]/.test(s.replace(/\\./g, ''))) {
    throw new Error(`route pattern part "${s}" is not a literal: extend expandPattern`);
  }
  return literal;
}

// Every route registration with a literal pattern in server/**/*.cpp: [{method, pattern, file}].
function serverRoutes() {
  const call = /\.(Get|Post|Put|Patch|Delete)\(\s*(?:R"\(([^]*?)\)"|"((?:[^"\\]|\\.)*)")/g;
  const out = [];
  const walk = (dir) => {
    for (const e of readdirSync(dir, { withFileTypes: true })) {
      const p = join(dir, e.name);
      if (e.isDirectory()) walk(p);
      else if (e.name.endsWith('.cpp')) {
        for (const m of readFileSync(p, 'utf8').matchAll(call)) {
          const pattern = m[2] ?? m[3].replace(/\\\\/g, '\\');
          out.push({ method: m[1].toLowerCase(), pattern, file: p.slice(root.length + 1) });
        }
      }
    }
  };
  walk(join(root, 'server'));
  return out;
}

const fullMatch = (pattern, path) => new RegExp(`^(?:${pattern})$`).test(path);
const templateRegex = (t) =>
  `${t.replace(/[.*+?^$()|[\]\\]/g, '\\$&').replaceAll('{id}', '[^/]+').replaceAll('{object}', '[^/]+').replaceAll('{tile}', '[^/]+').replaceAll('{block}', '[^/]+')}`;

describe('proto/openapi.yaml', () => {
  it('is a valid OpenAPI 3.1 document', async () => {
    const api = await SwaggerParser.validate(spec);
    assert.match(api.openapi, /^3\.1\./);
  });

  it('documents every route the server registers, and only those', async () => {
    const documented = await documentedRoutes();
    const registered = serverRoutes();
    assert.ok(registered.length >= 5, `found only ${registered.length} routes in server/`);
    for (const r of registered) {
      for (const path of expandPattern(r.pattern)) {
        const doc = documented.find((d) => d.method === r.method && fullMatch(templateRegex(d.template), path));
        assert.ok(doc, `${r.method.toUpperCase()} ${path} (${r.file}) is served but not in openapi.yaml`);
      }
    }
    for (const d of documented) {
      const served = registered.some((r) => r.method === d.method && fullMatch(r.pattern, concrete(d.template)));
      assert.ok(served, `${key(d)} is in openapi.yaml but no route in server/ serves it`);
    }
  });
});

describe('a running stipple-server', { skip: !process.env.STIPPLE_SERVER && 'STIPPLE_SERVER not set' }, () => {
  let server;
  let work;
  let base;
  let unknownDetail; // the server's detail for an unrouted request, method and path cut out

  before(async () => {
    work = mkdtempSync(join(tmpdir(), 'stipple_contract_'));
    const portFile = join(work, 'port');
    server = spawn(process.env.STIPPLE_SERVER, ['--host', '127.0.0.1', '--port', '0', '--port-file', portFile,
      '--data', join(work, 'data'), '--workers', '0', '--web', join(work, 'no-web')], { stdio: 'ignore' });
    const deadline = Date.now() + 15000;
    for (;;) {
      if (existsSync(portFile) && readFileSync(portFile, 'utf8').trim()) {
        base = `http://127.0.0.1:${readFileSync(portFile, 'utf8').trim()}`;
        if ((await fetch(`${base}/healthz`).catch(() => null))?.ok) break;
      }
      assert.ok(Date.now() < deadline, 'stipple-server did not answer /healthz within 15 s');
      await new Promise((r) => setTimeout(r, 20));
    }
    const probe = await send('put', '/no/such/route');
    assert.equal(probe.status, 404);
    unknownDetail = probe.detail.replace('PUT', '<M>').replace('/no/such/route', '<P>');
  });
  after(() => {
    server?.kill('SIGTERM');
    if (work) rmSync(work, { recursive: true, force: true });
  });

  async function send(method, path) {
    const init = { method: method.toUpperCase() };
    if (method !== 'get') init.body = '';
    const r = await fetch(base + path, init);
    const body = await r.text();
    let detail = '';
    if ((r.headers.get('content-type') ?? '').startsWith('application/problem+json')) {
      detail = JSON.parse(body).detail ?? '';
    }
    return { status: r.status, detail };
  }
  const unrouted = (r, method, path) =>
    r.status === 405 ||
    (r.status === 404 && r.detail === unknownDetail.replace('<M>', method.toUpperCase()).replace('<P>', path));

  it('tells an unrouted request apart by its answer', () => {
    assert.ok(unknownDetail.includes('<M>') && unknownDetail.includes('<P>'), `unknown-route detail: ${unknownDetail}`);
  });

  it('routes every documented method and path', async () => {
    for (const d of await documentedRoutes()) {
      const path = concrete(d.template);
      const r = await send(d.method, path);
      assert.ok(!unrouted(r, d.method, path), `${key(d)} is documented but the server has no route (${r.status} ${r.detail})`);
    }
  });

  it('answers every undocumented method on a documented path as an unknown route', async () => {
    const documented = await documentedRoutes();
    for (const template of new Set(documented.map((d) => d.template))) {
      for (const method of METHODS) {
        if (documented.some((d) => d.template === template && d.method === method)) continue;
        const path = concrete(template);
        const r = await send(method, path);
        assert.ok(unrouted(r, method, path), `${method.toUpperCase()} ${template} answers ${r.status} but is not documented`);
      }
    }
  });
});
