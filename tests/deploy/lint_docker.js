// SPDX-License-Identifier: Apache-2.0
// Lint of the container files, offline (Docker itself cannot run on the development machines):
//   node lint_docker.js DOCKERFILE COMPOSE.yaml MESHADAPT_SERVER_BIN MESHADAPT_LOAD_BIN
// 1. the Dockerfile through two linters from npm: dockerfile-utils (the parser and validator behind the
//    VS Code Docker extension: instruction syntax, flags, JSON forms, every setting as an error) and
//    dockerfilelint (best practices: apt lists, sudo, ...);
// 2. what the image promises: a Debian 12 build stage running install-deps.sh and build-stage.sh (the
//    scripts CI runs on the host), a Debian 12 slim runtime stage installing runtime-packages.txt, a numeric
//    non-root USER created there, EXPOSE 50051 9464, a HEALTHCHECK running `meshadapt health` with a start
//    period, OCI labels (title, description, version = CMake's, licenses, source), meshadapt-server
//    as exec-form ENTRYPOINT, ENV keys that are real server flags;
// 3. compose.yaml: the server built from this Dockerfile, environment keys that are server flags, a load
//    service running meshadapt-load with flags it has, after the server is healthy.
'use strict';
const fs = require('fs');
const path = require('path');
const {execFileSync} = require('child_process');
const npmRequire = require('module').createRequire(path.join(__dirname, '.npm', 'node_modules', 'x.js'));
const utils = npmRequire('dockerfile-utils');
const {DockerfileParser} = npmRequire('dockerfile-ast');
const dockerfilelint = npmRequire('dockerfilelint');
const YAML = npmRequire('yaml');

const [dockerfilePath, composePath, serverBin, loadBin] = process.argv.slice(2);
if (!loadBin) {
  console.error('usage: lint_docker.js DOCKERFILE COMPOSE.yaml MESHADAPT_SERVER_BIN MESHADAPT_LOAD_BIN');
  process.exit(2);
}
const content = fs.readFileSync(dockerfilePath, 'utf8');

const projectVersion = /project\(meshadapt VERSION ([0-9.]+)/.exec(
  fs.readFileSync(path.join(path.dirname(dockerfilePath), '..', '..', 'CMakeLists.txt'), 'utf8'))[1];
const serverEnv = new Set(execFileSync(serverBin, ['--help'], {encoding: 'utf8'}).match(/MESHADAPT_[A-Z_]+/g));

// Problems with the Dockerfile text `content` (empty: clean).
function lintDockerfile(content) {
  const problems = [];
  const expect = (cond, what) => { if (!cond) problems.push(what); };
  // 1. Linters.
  const E = utils.ValidationSeverity.ERROR;
  const diagnostics = utils.validate(content, {
    deprecatedMaintainer: E, directiveCasing: E, emptyContinuationLine: E, instructionCasing: E,
    instructionCmdMultiple: E, instructionEntrypointMultiple: E, instructionHealthcheckMultiple: E,
    instructionJSONInSingleQuotes: E, instructionWorkdirRelative: E,
  });
  for (const d of diagnostics) problems.push(`dockerfile-utils: line ${d.range.start.line + 1}: ${d.message}`);
  const lines = content.split('\n');
  for (const item of dockerfilelint.run(path.dirname(dockerfilePath), content)) {
    // dockerfilelint 1.8 reads HEALTHCHECK flags with /--\w+/, which cuts --start-period to "--start" and
    // calls it unknown; dockerfile-utils above checks the flags and their values properly.
    if (item.title === 'Invalid Argument Format' && /^HEALTHCHECK\s/.test(lines[item.line - 1] || '') &&
        /--start-period=/.test(lines[item.line - 1])) {
      continue;
    }
    problems.push(`dockerfilelint: line ${item.line}: ${item.title}: ${item.description}`);
  }

  // 2. Structure, stage by stage.
  const dockerfile = DockerfileParser.parse(content);
  const stages = [];
  for (const ins of dockerfile.getInstructions()) {
    if (ins.getKeyword() === 'FROM') stages.push({from: ins, ins: []});
    else if (stages.length) stages[stages.length - 1].ins.push(ins);
  }
  expect(stages.length === 2, `expected 2 stages (build, runtime), found ${stages.length}`);
  if (stages.length === 2) {
    const [build, runtime] = stages;
    const args = (stage, keyword) => stage.ins.filter((i) => i.getKeyword() === keyword)
      .map((i) => i.getTextContent().replace(/^\s*\w+\s+/, ''));
    expect(build.from.getImage() === 'debian:12' && build.from.getBuildStage() === 'build',
      `build stage is "${build.from.getImage()} AS ${build.from.getBuildStage()}", not "debian:12 AS build"`);
    expect(runtime.from.getImage() === 'debian:12-slim', `runtime stage is ${runtime.from.getImage()}, not debian:12-slim`);
    const buildRuns = args(build, 'RUN').join('\n');
    expect(/bash deploy\/install-deps\.sh/.test(buildRuns), 'build stage does not run deploy/install-deps.sh');
    expect(/bash deploy\/docker\/build-stage\.sh \/opt\/meshadapt/.test(buildRuns),
      'build stage does not run deploy/docker/build-stage.sh /opt/meshadapt');
    const runtimeRuns = args(runtime, 'RUN').join('\n');
    expect(/runtime-packages\.txt/.test(runtimeRuns) && /apt-get install/.test(runtimeRuns),
      'runtime stage does not apt-get install runtime-packages.txt');
    expect(!/install-deps|build-essential|-dev\b/.test(runtimeRuns), 'runtime stage installs build dependencies');
    expect(args(runtime, 'COPY').some((a) => /--from=build \/opt\/meshadapt\/bin\//.test(a)),
      'runtime stage does not copy /opt/meshadapt/bin from the build stage');
    const user = args(runtime, 'USER');
    const uid = user.length === 1 ? /^(\d+)(?::\d+)?$/.exec(user[0]) : null;
    expect(uid && Number(uid[1]) > 0, `runtime USER "${user}" is not one numeric non-root user`);
    expect(uid && new RegExp(`useradd [^\\n]*--uid ${uid[1]}\\b`).test(runtimeRuns), 'the USER is not created by useradd');
    const exposed = args(runtime, 'EXPOSE').join(' ').split(/\s+/);
    expect(exposed.includes('50051') && exposed.includes('9464'), `EXPOSE ${exposed} lacks 50051 and 9464`);
    const health = args(runtime, 'HEALTHCHECK');
    expect(health.length === 1 && /CMD \[\s*"meshadapt",\s*"health",\s*"--server"/.test(health[0]),
      'HEALTHCHECK is not CMD ["meshadapt", "health", "--server", ...]');
    expect(health.length === 1 && /--start-period=\d+s/.test(health[0]), 'HEALTHCHECK has no --start-period');
    // OCI annotations on the runtime image; the version is the CMake project's.
    const labels = {};
    for (const ins of runtime.ins.filter((i) => i.getKeyword() === 'LABEL')) {
      for (const p of ins.getProperties()) labels[p.getName()] = (p.getValue() || '').replace(/^"|"$/g, '');
    }
    for (const key of ['title', 'description', 'version', 'licenses', 'source']) {
      expect(labels[`org.opencontainers.image.${key}`], `no LABEL org.opencontainers.image.${key}`);
    }
    const argDefault = (name) => {
      const a = runtime.ins.find((i) => i.getKeyword() === 'ARG' && i.getTextContent().includes(`${name}=`));
      return a ? /=\s*"?([^"\s]*)/.exec(a.getTextContent().replace(/^\s*ARG\s+/, ''))[1] : undefined;
    };
    const version = (labels['org.opencontainers.image.version'] || '').replace(/^\$\{?VERSION\}?$/, argDefault('VERSION'));
    expect(version === projectVersion, `image version label ${version} is not the CMake project version ${projectVersion}`);
    expect(labels['org.opencontainers.image.licenses'] === 'Apache-2.0', 'image licenses label is not Apache-2.0');
    const entry = args(runtime, 'ENTRYPOINT');
    expect(entry.length === 1 && /^\[\s*"meshadapt-server"\s*\]$/.test(entry[0]), 'ENTRYPOINT is not ["meshadapt-server"]');
    const envKeys = args(runtime, 'ENV').join(' ').match(/MESHADAPT_[A-Z_]+(?==)/g) || [];
    expect(envKeys.length > 0, 'runtime stage sets no MESHADAPT_* defaults');
    for (const key of envKeys) expect(serverEnv.has(key), `ENV ${key} is not a meshadapt-server flag`);
  }
  return problems;
}

const problems = lintDockerfile(content);
const expect = (cond, what) => { if (!cond) problems.push(what); };

// 3. compose.yaml.
const compose = YAML.parse(fs.readFileSync(composePath, 'utf8'));
const server = compose.services && compose.services.meshadapt;
const load = compose.services && compose.services.load;
expect(server && load, 'compose.yaml needs the services meshadapt and load');
if (server && load) {
  const composeDir = path.dirname(composePath);
  const context = path.resolve(composeDir, server.build.context);
  expect(path.resolve(context, server.build.dockerfile) === path.resolve(dockerfilePath),
    'compose meshadapt service is not built from deploy/docker/Dockerfile');
  for (const key of Object.keys(server.environment || {})) {
    expect(serverEnv.has(key), `compose environment ${key} is not a meshadapt-server flag`);
  }
  expect(server.stop_grace_period && parseInt(server.stop_grace_period, 10) >
    Number((server.environment || {}).MESHADAPT_GRACE_PERIOD || 30), 'stop_grace_period does not cover the drain');
  expect(load.image === server.image, 'load service does not use the server image');
  expect(JSON.stringify(load.entrypoint) === '["meshadapt-load"]', 'load entrypoint is not meshadapt-load');
  expect(load.depends_on && load.depends_on.meshadapt && load.depends_on.meshadapt.condition === 'service_healthy',
    'load does not wait for a healthy server');
  expect(load.restart === 'no', 'load is not one-shot (restart: "no")');
  const loadHelp = execFileSync(loadBin, ['--help'], {encoding: 'utf8'});
  for (const arg of load.command || []) {
    const flag = /^(--[a-z-]+)/.exec(arg);
    expect(flag && new RegExp(`${flag[1]}\\b`).test(loadHelp), `load argument ${arg} is not a meshadapt-load flag`);
  }
  expect((load.command || []).some((a) => /^--server=dns:\/\/\/meshadapt:50051$/.test(a)),
    'load does not balance over dns:///meshadapt:50051');
}

if (problems.length) {
  for (const p of problems) console.error(`docker: ${p}`);
  process.exit(1);
}

// Broken copies of the Dockerfile that must fail, so a check that passes everything is caught.
const mutations = {
  'runs as root': (t) => t.replace(/^USER .*$/m, 'USER root'),
  'no health check': (t) => t.replace(/^HEALTHCHECK[^]*?\]\n/m, ''),
  'runtime stage on the full image': (t) => t.replace('FROM debian:12-slim', 'FROM debian:12'),
  'shell-form entrypoint': (t) => t.replace('ENTRYPOINT ["meshadapt-server"]', 'ENTRYPOINT meshadapt-server'),
  'unknown flag variable': (t) => t.replace('MESHADAPT_LOG_FORMAT=json', 'MESHADAPT_LOG_STYLE=json'),
  'misspelt instruction': (t) => t.replace('EXPOSE 50051', 'EXPOSES 50051'),
  'health check without a start period': (t) => t.replace(/--start-period=\S+ /, ''),
  'no OCI source label': (t) => t.replace(/^\s*org\.opencontainers\.image\.source=.*$/m, '      x=y'),
  'no OCI labels': (t) => t.replace(/^LABEL [^]*?\n(?=\S)/m, ''),
  'stale version label': (t) => t.replace(/^ARG VERSION=.*$/m, 'ARG VERSION=0.0.9'),
};
for (const [name, mutate] of Object.entries(mutations)) {
  const broken = mutate(content);
  if (broken === content || lintDockerfile(broken).length === 0) {
    console.error(`docker: the checks did not reject a broken Dockerfile: ${name}`);
    process.exit(1);
  }
}
console.log(`docker: Dockerfile clean (dockerfile-utils, dockerfilelint, structure), compose.yaml checked; ` +
  `${Object.keys(mutations).length} broken Dockerfiles rejected`);
