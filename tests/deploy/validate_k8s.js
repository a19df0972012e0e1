// SPDX-License-Identifier: Apache-2.0
// Offline check of the rendered Kubernetes manifests (`kubectl kustomize deploy/k8s`):
//   node validate_k8s.js RENDERED.yaml MESHADAPT_SERVER_BIN DOCKERFILE
// 1. every object against the Kubernetes OpenAPI JSON schema (npm kubernetes-models, Kubernetes 1.27+
//    schemas: wrong types, missing required fields, bad quantities);
// 2. what deploy/k8s promises: a headless Service over the pods' labels, native gRPC probes on the health
//    service, a termination grace period covering preStop + the server's drain, memory limit over the
//    admission budget, CPU = workers, an HPA on CPU and a PDB over the same pods, ConfigMap keys that are
//    real server flags (meshadapt-server --help lists each MESHADAPT_* variable), the image's user, pods
//    spread over nodes, their own ServiceAccount without a token, a NetworkPolicy admitting only the gRPC
//    and metrics ports, connections aged out so clients find new pods;
// 3. that the checks bite: broken copies of the manifests must each be rejected.
'use strict';
const fs = require('fs');
const path = require('path');
const {execFileSync} = require('child_process');
const npmRequire = require('module').createRequire(path.join(__dirname, '.npm', 'node_modules', 'x.js'));
const YAML = npmRequire('yaml');

const [renderedPath, serverBin, dockerfilePath] = process.argv.slice(2);
if (!dockerfilePath) {
  console.error('usage: validate_k8s.js RENDERED.yaml MESHADAPT_SERVER_BIN DOCKERFILE');
  process.exit(2);
}
const objects = YAML.parseAllDocuments(fs.readFileSync(renderedPath, 'utf8')).map((d) => d.toJSON()).filter(Boolean);
const serverEnv = new Set(execFileSync(serverBin, ['--help'], {encoding: 'utf8'}).match(/MESHADAPT_[A-Z_]+/g));
const dockerUser = /^USER\s+(\d+)/m.exec(fs.readFileSync(dockerfilePath, 'utf8'));

// apiVersion "apps/v1" -> kubernetes-models/apps/v1, "v1" -> kubernetes-models/v1.
function schemaCheck(obj) {
  const models = npmRequire(`kubernetes-models/${obj.apiVersion}`);
  const Model = models[obj.kind];
  if (!Model) throw new Error(`no schema for ${obj.apiVersion} ${obj.kind}`);
  new Model(obj).validate();
}

// "2Gi" / "1536MiB" / "512Mi" / "4000000" -> bytes.
function bytes(q) {
  const m = /^(\d+(?:\.\d+)?)\s*([KMGT]i?)?B?$/.exec(String(q));
  if (!m) throw new Error(`not a size: ${q}`);
  const unit = {K: 1e3, M: 1e6, G: 1e9, T: 1e12, Ki: 1024, Mi: 1024 ** 2, Gi: 1024 ** 3, Ti: 1024 ** 4}[m[2]] || 1;
  return Number(m[1]) * unit;
}
function cores(q) {
  const s = String(q);
  return s.endsWith('m') ? Number(s.slice(0, -1)) / 1000 : Number(s);
}
function matches(selector, labels) {
  return Object.entries(selector || {}).every(([k, v]) => labels[k] === v) && Object.keys(selector || {}).length > 0;
}

// Returns the list of problems (empty: all good).
function check(objs) {
  const problems = [];
  const expect = (cond, what) => { if (!cond) problems.push(what); };
  for (const obj of objs) {
    try {
      schemaCheck(obj);
    } catch (e) {
      problems.push(`${obj.kind}/${obj.metadata && obj.metadata.name}: schema: ${e.message}`);
    }
  }
  const one = (kind) => {
    const found = objs.filter((o) => o.kind === kind);
    expect(found.length === 1, `expected one ${kind}, found ${found.length}`);
    return found[0];
  };
  const deploy = one('Deployment');
  const service = one('Service');
  const hpa = one('HorizontalPodAutoscaler');
  const pdb = one('PodDisruptionBudget');
  const config = one('ConfigMap');
  const account = one('ServiceAccount');
  const policy = one('NetworkPolicy');
  one('Namespace');
  if (problems.length) return problems;

  const podLabels = deploy.spec.template.metadata.labels;
  const pod = deploy.spec.template.spec;
  const c = pod.containers.find((x) => x.name === 'meshadapt');
  expect(c, 'Deployment: no container named meshadapt');
  if (!c) return problems;
  const grpcPort = (c.ports || []).find((p) => p.name === 'grpc');
  expect(grpcPort && grpcPort.containerPort === 50051, 'container port grpc is not 50051');
  expect((c.ports || []).some((p) => p.name === 'metrics' && p.containerPort === 9464), 'container port metrics is not 9464');

  // Flags: the ConfigMap the pod reads is the generated one, and each key is a server flag.
  const envFrom = (c.envFrom || []).map((e) => e.configMapRef && e.configMapRef.name);
  expect(envFrom.includes(config.metadata.name), `container envFrom ${envFrom} does not read ConfigMap ${config.metadata.name}`);
  const env = config.data || {};
  for (const key of Object.keys(env)) expect(serverEnv.has(key), `ConfigMap key ${key} is not a meshadapt-server flag`);
  expect(env.MESHADAPT_LISTEN && env.MESHADAPT_LISTEN.endsWith(':50051'), 'MESHADAPT_LISTEN is not port 50051');
  expect(env.MESHADAPT_METRICS_LISTEN && env.MESHADAPT_METRICS_LISTEN.endsWith(':9464'), 'MESHADAPT_METRICS_LISTEN is not port 9464');

  // Probes: native gRPC on the serving port.
  for (const probe of ['startupProbe', 'readinessProbe', 'livenessProbe']) {
    expect(c[probe] && c[probe].grpc && c[probe].grpc.port === 50051, `${probe} is not a gRPC probe on 50051`);
  }

  // Termination: preStop, then the drain (MESHADAPT_GRACE_PERIOD), all within the grace period; liveness
  // cannot fire during a drain.
  const preStop = c.lifecycle && c.lifecycle.preStop && c.lifecycle.preStop.exec && c.lifecycle.preStop.exec.command;
  expect(preStop && preStop[0] === 'sleep', 'no preStop sleep');
  const preStopS = preStop ? Number(preStop[1]) : 0;
  const drainS = Number(env.MESHADAPT_GRACE_PERIOD);
  expect(drainS > 0, 'MESHADAPT_GRACE_PERIOD not set');
  const termS = pod.terminationGracePeriodSeconds;
  expect(termS >= preStopS + drainS + 5,
    `terminationGracePeriodSeconds ${termS} < preStop ${preStopS} + drain ${drainS} + 5`);
  const live = c.livenessProbe || {};
  expect((live.periodSeconds || 10) * (live.failureThreshold || 3) >= termS,
    'liveness could kill a draining container (periodSeconds x failureThreshold < terminationGracePeriodSeconds)');

  // Sizing: requests = limits; the admission budget plus the idle server fit the memory limit; one worker
  // per requested core.
  const res = c.resources || {};
  const req = res.requests || {};
  const lim = res.limits || {};
  expect(req.memory && lim.memory && bytes(req.memory) === bytes(lim.memory), 'memory request != limit');
  expect(req.cpu && lim.cpu && cores(req.cpu) === cores(lim.cpu), 'cpu request != limit');
  expect(env.MESHADAPT_MAX_MEMORY && lim.memory &&
    bytes(env.MESHADAPT_MAX_MEMORY) + 256 * 1024 ** 2 <= bytes(lim.memory),
    `MESHADAPT_MAX_MEMORY ${env.MESHADAPT_MAX_MEMORY} + 256 MiB exceeds the memory limit ${lim.memory}`);
  expect(Number(env.MESHADAPT_WORKERS) === cores(req.cpu || 0), 'MESHADAPT_WORKERS != cpu request');

  // Security: the image's non-root user.
  const uid = (pod.securityContext || {}).runAsUser;
  expect(pod.securityContext && pod.securityContext.runAsNonRoot === true, 'runAsNonRoot not set');
  expect(dockerUser && Number(dockerUser[1]) === uid, `runAsUser ${uid} is not the Dockerfile's USER`);

  // Identity: the pods' own ServiceAccount, no API token mounted (neither by it nor by the pod spec).
  expect(pod.serviceAccountName === account.metadata.name,
    `pods run as ServiceAccount ${pod.serviceAccountName}, not ${account.metadata.name}`);
  expect(account.automountServiceAccountToken === false, 'ServiceAccount automounts its token');
  expect(pod.automountServiceAccountToken === false, 'pod spec does not set automountServiceAccountToken: false');

  // Spread: replicas on different nodes when possible, never blocking scheduling.
  const spread = (pod.topologySpreadConstraints || []).find((t) => t.topologyKey === 'kubernetes.io/hostname');
  expect(spread, 'no topologySpreadConstraints on kubernetes.io/hostname');
  if (spread) {
    expect(spread.maxSkew === 1, `topology spread maxSkew ${spread.maxSkew}, not 1`);
    expect(spread.whenUnsatisfiable === 'ScheduleAnyway', 'topology spread is not ScheduleAnyway');
    expect(matches((spread.labelSelector || {}).matchLabels, podLabels), 'topology spread selector does not match the pods');
  }

  // NetworkPolicy: ingress to these pods on exactly the gRPC and metrics ports, and only there (a rule
  // without ports would admit every port).
  expect(matches(policy.spec.podSelector.matchLabels, podLabels), 'NetworkPolicy does not select the pods');
  expect((policy.spec.policyTypes || []).includes('Ingress'), 'NetworkPolicy does not restrict Ingress');
  const containerPort = (p) => {
    const named = (c.ports || []).find((x) => x.name === p);
    return named ? named.containerPort : p;
  };
  const admitted = new Set();
  for (const rule of policy.spec.ingress || []) {
    expect(rule.ports && rule.ports.length > 0, 'NetworkPolicy has an ingress rule for every port');
    for (const p of rule.ports || []) {
      expect((p.protocol || 'TCP') === 'TCP' && p.endPort === undefined, `NetworkPolicy port ${p.port} is not one TCP port`);
      admitted.add(containerPort(p.port));
    }
  }
  expect(admitted.size === 2 && admitted.has(50051) && admitted.has(9464),
    `NetworkPolicy admits ports ${[...admitted]}, not exactly 50051 and 9464`);

  // Connection age: long-lived clients re-resolve and reach new pods; the grace covers what a drain allows.
  const age = Number(env.MESHADAPT_MAX_CONNECTION_AGE);
  const ageGrace = Number(env.MESHADAPT_MAX_CONNECTION_AGE_GRACE);
  expect(age > 0, 'MESHADAPT_MAX_CONNECTION_AGE not set (clients would never see pods the HPA adds)');
  expect(age <= hpa.spec.behavior.scaleDown.stabilizationWindowSeconds,
    'MESHADAPT_MAX_CONNECTION_AGE exceeds the scale-down window (new pods could sit idle until scaled down)');
  expect(ageGrace >= drainS, `MESHADAPT_MAX_CONNECTION_AGE_GRACE ${ageGrace} < the drain's ${drainS} s`);

  // Balancing: a headless Service over exactly these pods, gRPC port 50051.
  expect(service.spec.clusterIP === 'None', 'Service is not headless (clusterIP: None)');
  expect(matches(service.spec.selector, podLabels), 'Service selector does not match the pod labels');
  expect(matches(deploy.spec.selector.matchLabels, podLabels), 'Deployment selector does not match its pods');
  expect(service.spec.ports.some((p) => p.name === 'grpc' && p.port === 50051), 'Service has no grpc port 50051');
  expect(service.metadata.name === 'meshadapt', 'Service is not named meshadapt (the documented DNS name)');

  // Scaling and disruptions.
  expect(hpa.apiVersion === 'autoscaling/v2', 'HPA is not autoscaling/v2');
  expect(hpa.spec.scaleTargetRef.kind === 'Deployment' && hpa.spec.scaleTargetRef.name === deploy.metadata.name,
    'HPA does not target the Deployment');
  expect(hpa.spec.metrics.some((m) => m.type === 'Resource' && m.resource.name === 'cpu'), 'HPA does not scale on CPU');
  expect(hpa.spec.minReplicas >= 2, 'HPA minReplicas < 2 (a drain would leave no replica)');
  expect(deploy.spec.replicas === undefined, 'Deployment sets replicas (the HPA owns them)');
  expect(matches(pdb.spec.selector.matchLabels, podLabels), 'PDB selector does not match the pods');
  expect(pdb.spec.maxUnavailable !== undefined && pdb.spec.maxUnavailable < hpa.spec.minReplicas,
    'PDB maxUnavailable must be below minReplicas');
  return problems;
}

const problems = check(objects);
if (problems.length) {
  for (const p of problems) console.error(`k8s: ${p}`);
  process.exit(1);
}

// Broken copies that must fail, so a check that silently passes everything is caught.
const container = (objs) => objs.find((o) => o.kind === 'Deployment').spec.template.spec.containers[0];
const mutations = {
  'probe port as a string': (o) => { container(o).readinessProbe.grpc.port = 'grpc-port'; },
  'memory limit not a quantity': (o) => { container(o).resources.limits.memory = 'two gigs'; },
  'Service with a cluster IP': (o) => { o.find((x) => x.kind === 'Service').spec.clusterIP = '10.0.0.1'; },
  'unknown flag in the ConfigMap': (o) => { o.find((x) => x.kind === 'ConfigMap').data.MESHADAPT_NO_SUCH_FLAG = '1'; },
  'grace period shorter than the drain': (o) => {
    o.find((x) => x.kind === 'Deployment').spec.template.spec.terminationGracePeriodSeconds = 30;
  },
  'HPA missing its target': (o) => { delete o.find((x) => x.kind === 'HorizontalPodAutoscaler').spec.scaleTargetRef; },
  'no topology spread': (o) => { delete o.find((x) => x.kind === 'Deployment').spec.template.spec.topologySpreadConstraints; },
  'topology spread that blocks scheduling': (o) => {
    o.find((x) => x.kind === 'Deployment').spec.template.spec.topologySpreadConstraints[0].whenUnsatisfiable = 'DoNotSchedule';
  },
  'pods on the default ServiceAccount': (o) => { delete o.find((x) => x.kind === 'Deployment').spec.template.spec.serviceAccountName; },
  'ServiceAccount token mounted': (o) => { o.find((x) => x.kind === 'ServiceAccount').automountServiceAccountToken = true; },
  'pod mounting the token': (o) => { delete o.find((x) => x.kind === 'Deployment').spec.template.spec.automountServiceAccountToken; },
  'no NetworkPolicy': (o) => { o.splice(o.findIndex((x) => x.kind === 'NetworkPolicy'), 1); },
  'NetworkPolicy admitting every port': (o) => { o.find((x) => x.kind === 'NetworkPolicy').spec.ingress.push({}); },
  'NetworkPolicy admitting port 22': (o) => { o.find((x) => x.kind === 'NetworkPolicy').spec.ingress[0].ports.push({port: 22}); },
  'NetworkPolicy without the metrics port': (o) => {
    const rule = o.find((x) => x.kind === 'NetworkPolicy').spec.ingress[0];
    rule.ports = rule.ports.filter((p) => p.port !== 'metrics' && p.port !== 9464);
  },
  'no max connection age': (o) => { delete o.find((x) => x.kind === 'ConfigMap').data.MESHADAPT_MAX_CONNECTION_AGE; },
};
for (const [name, mutate] of Object.entries(mutations)) {
  const copy = JSON.parse(JSON.stringify(objects));
  mutate(copy);
  let caught;
  try {
    caught = check(copy).length > 0;
  } catch (e) {
    caught = true;
  }
  if (!caught) {
    console.error(`k8s: the checks did not reject a broken copy: ${name}`);
    process.exit(1);
  }
}
console.log(`k8s: ${objects.length} objects valid (${objects.map((o) => o.kind).join(', ')}); ` +
  `${Object.keys(mutations).length} broken copies rejected`);
