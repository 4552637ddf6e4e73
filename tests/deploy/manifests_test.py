#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""What must hold between the deployment files, checked without a container
runtime or a cluster: deploy/Dockerfile, deploy/compose.yaml,
deploy/kubernetes/*.yaml, deploy/systemd/*, deploy/nginx/*, parsed (YAML with
python3-yaml) and compared with each other and with the flags the real
binaries accept (their --help, when built: --bin-dir).

Run from the repository root: tests/deploy/manifests_test.py --bin-dir build/bin
"""
import argparse
import configparser
import os
import re
import shlex
import subprocess
import sys
import unittest

import yaml

ROOT = os.getcwd()
BIN_DIR = ""
# Server flags that name a file the server reads: in Kubernetes they must come
# from a mounted Secret.
SECRET_FLAGS = ("--tls-cert", "--tls-key", "--client-ca", "--tokens")


def path(*parts):
    return os.path.join(ROOT, *parts)


def load_yaml_docs(*parts):
    with open(path(*parts), encoding="utf-8") as f:
        return [doc for doc in yaml.safe_load_all(f) if doc is not None]


def parse_dockerfile(*parts):
    """[(stage name, [(INSTRUCTION, argument text)])], continuation lines joined."""
    stages = []
    logical = ""
    with open(path(*parts), encoding="utf-8") as f:
        for raw in f:
            line = raw.rstrip("\n")
            if not logical and (not line.strip() or line.lstrip().startswith("#")):
                continue
            if line.endswith("\\"):
                logical += line[:-1] + " "
                continue
            logical += line
            keyword, _, argument = logical.strip().partition(" ")
            logical = ""
            keyword = keyword.upper()
            if keyword == "FROM":
                words = argument.split()
                name = words[2] if len(words) >= 3 and words[1].upper() == "AS" else ""
                stages.append((name, [("FROM", argument)]))
            else:
                stages[-1][1].append((keyword, argument))
    return stages


def json_or_shell(argument):
    """The words of an exec-form (JSON) or shell-form CMD/ENTRYPOINT."""
    argument = argument.strip()
    if argument.startswith("["):
        return yaml.safe_load(argument)
    return shlex.split(argument)


def flag_value(args, flag):
    """The value of `flag` in args (`--flag=v` or `--flag v`), None when absent."""
    for i, arg in enumerate(args):
        if arg == flag and i + 1 < len(args):
            return args[i + 1]
        if arg.startswith(flag + "="):
            return arg[len(flag) + 1:]
    return None


def port_of(address):
    return int(address.rsplit(":", 1)[1])


def flags_in(args):
    return {arg.split("=", 1)[0] for arg in args if arg.startswith("--")}


def help_of(binary, *subcommand):
    """`binary [subcommand] --help`, or None when the binary is not built."""
    exe = os.path.join(BIN_DIR, binary) if BIN_DIR else ""
    if not exe or not os.access(exe, os.X_OK):
        return None
    out = subprocess.run([exe, *subcommand, "--help"], capture_output=True, text=True, timeout=60)
    return out.stdout + out.stderr


class Dockerfile:
    def __init__(self):
        self.stages = parse_dockerfile("deploy", "Dockerfile")
        self.runtime = self.stages[-1][1]

    def last(self, keyword):
        values = [a for k, a in self.runtime if k == keyword]
        return values[-1] if values else None

    def exposed(self):
        ports = set()
        for k, a in self.runtime:
            if k == "EXPOSE":
                ports |= {int(p.split("/")[0]) for p in a.split()}
        return ports

    def command(self):
        return json_or_shell(self.last("ENTRYPOINT")) + json_or_shell(self.last("CMD"))

    def title(self):
        for k, a in self.runtime:
            if k == "LABEL":
                match = re.search(r'org\.opencontainers\.image\.title="([^"]+)"', a)
                if match:
                    return match.group(1)
        return None


def image_name(image):
    """"registry/gkplan:tag" -> "gkplan"."""
    return image.rsplit("/", 1)[-1].split(":", 1)[0]


class DockerfileTest(unittest.TestCase):
    def setUp(self):
        self.docker = Dockerfile()

    def test_builds_on_debian_12_in_two_stages(self):
        self.assertGreaterEqual(len(self.docker.stages), 2)
        for _, instructions in self.docker.stages:
            base = instructions[0][1].split()[0]
            self.assertRegex(base, r"^debian:12(-slim)?$")

    def test_runtime_stage_installs_nothing_but_copies_binaries_and_libraries(self):
        for keyword, argument in self.docker.runtime:
            if keyword == "RUN":
                self.assertNotRegex(argument, r"apt-get|apt |dpkg -i|pip ")
        copies = [a for k, a in self.docker.runtime if k == "COPY"]
        self.assertTrue(any(a.startswith("--from=") for a in copies), copies)

    def test_runs_as_a_non_root_user(self):
        user = self.docker.last("USER")
        self.assertIsNotNone(user)
        self.assertNotIn(user.split(":")[0], ("0", "root"))

    def test_default_command_listens_on_the_exposed_service_and_health_ports(self):
        command = self.docker.command()
        listen = flag_value(command, "--listen")
        health = flag_value(command, "--health-listen")
        self.assertIsNotNone(listen, command)
        self.assertIsNotNone(health, command)
        self.assertEqual({port_of(listen), port_of(health)}, self.docker.exposed())
        # Reachable from outside the container, not loopback only.
        self.assertTrue(listen.startswith("0.0.0.0:"), listen)
        self.assertTrue(health.startswith("0.0.0.0:"), health)

    def test_default_command_uses_only_flags_the_server_has(self):
        text = help_of("gkplan-server")
        if text is None:
            self.skipTest("gkplan-server not built")
        for flag in flags_in(self.docker.command()):
            self.assertIn(flag, text)


class ComposeTest(unittest.TestCase):
    def setUp(self):
        self.docker = Dockerfile()
        (self.compose,) = load_yaml_docs("deploy", "compose.yaml")
        self.services = self.compose["services"]

    def test_runs_the_server_the_simworld_the_perception_node_and_the_bridge(self):
        self.assertEqual(set(self.services), {"server", "simworld", "perception", "bridge"})

    def test_every_service_runs_the_image_the_dockerfile_builds(self):
        for name, service in self.services.items():
            self.assertEqual(image_name(service["image"]), self.docker.title(), name)
        built = [s for s in self.services.values() if "build" in s]
        self.assertTrue(built)
        for service in built:
            self.assertEqual(service["build"]["dockerfile"], "deploy/Dockerfile")
            self.assertEqual(os.path.normpath(path("deploy", service["build"]["context"])), ROOT)

    def test_server_publishes_the_ports_it_listens_on(self):
        server = self.services["server"]
        command = server.get("command") or json_or_shell(self.docker.last("CMD"))
        listen = port_of(flag_value(command, "--listen"))
        health = port_of(flag_value(command, "--health-listen"))
        published = {int(str(p).rsplit(":", 1)[1]) for p in server.get("ports", [])}
        self.assertEqual(published, {listen, health})
        self.assertTrue({listen, health} <= self.docker.exposed())

    def test_bridge_plans_on_the_server_service_at_its_port(self):
        server_port = port_of(flag_value(self.services["server"]["command"], "--listen"))
        target = flag_value(self.services["bridge"]["command"], "--server")
        self.assertEqual(target, f"server:{server_port}")

    def test_dds_services_share_one_network_and_domain_with_a_config_in_the_image(self):
        domains = set()
        for name in ("simworld", "perception", "bridge"):
            service = self.services[name]
            if name != "simworld":
                self.assertEqual(service.get("network_mode"), "service:simworld", name)
            domains.add(flag_value(service["command"], "--domain"))
            config = flag_value(service["command"], "--dds-config")
            self.assertTrue(config.startswith("/opt/gkplan/deploy/"), config)
            self.assertTrue(os.path.exists(path(config[len("/opt/gkplan/"):])), config)
        self.assertEqual(len(domains), 1, domains)
        self.assertNotIn(None, domains)

    def test_commands_use_only_flags_the_binaries_have(self):
        checks = [("server", "gkplan-server", ()), ("simworld", "gkplan-simworld", ()),
                  ("perception", "gkplan-perception", ("node",)), ("bridge", "gkplan-bridge", ())]
        for service, binary, subcommand in checks:
            text = help_of(binary, *subcommand)
            if text is None:
                continue
            for flag in flags_in(self.services[service]["command"]):
                self.assertIn(flag, text, f"{service}: {binary} has no {flag}")


class KubernetesTest(unittest.TestCase):
    def setUp(self):
        self.docker = Dockerfile()
        self.docs = load_yaml_docs("deploy", "kubernetes", "server.yaml")
        self.secrets = {d["metadata"]["name"]: d
                        for d in load_yaml_docs("deploy", "kubernetes", "examples", "secrets.yaml")}
        (self.deployment,) = self.of_kind("Deployment")
        self.pod = self.deployment["spec"]["template"]["spec"]
        (self.server,) = [c for c in self.pod["containers"] if c["name"] == "gkplan-server"]
        self.args = self.server.get("command", []) + self.server["args"]

    def of_kind(self, kind):
        return [d for d in self.docs if d["kind"] == kind]

    def container_port(self, container, port):
        """A probe's or Service's port (number or name) as a number."""
        for p in container.get("ports", []):
            if port in (p["containerPort"], p.get("name")):
                return p["containerPort"]
        self.fail(f"{container['name']}: no port {port!r}")

    def test_deployment_runs_three_replicas_of_the_dockerfile_image(self):
        self.assertEqual(self.deployment["spec"]["replicas"], 3)
        (compose,) = load_yaml_docs("deploy", "compose.yaml")
        for container in self.pod["containers"]:
            self.assertEqual(image_name(container["image"]), self.docker.title())
            self.assertEqual(container["image"], compose["services"]["server"]["image"])

    def test_container_ports_are_the_exposed_ones_and_the_ones_the_server_listens_on(self):
        ports = {p["name"]: p["containerPort"] for p in self.server["ports"]}
        self.assertEqual(set(ports.values()), self.docker.exposed())
        self.assertEqual(ports["grpc"], port_of(flag_value(self.args, "--listen")))
        self.assertEqual(ports["health"], port_of(flag_value(self.args, "--health-listen")))

    def test_every_probe_points_at_the_health_port(self):
        health = port_of(flag_value(self.args, "--health-listen"))
        for container in self.pod["containers"]:
            probes = [k for k in ("startupProbe", "readinessProbe", "livenessProbe") if k in container]
            self.assertIn("readinessProbe", probes, container["name"])
            self.assertIn("livenessProbe", probes, container["name"])
            for kind in probes:
                probe = container[kind]
                # The health port is plaintext gRPC; an HTTP or TCP probe would
                # not see NOT_SERVING.
                self.assertIn("grpc", probe, f"{container['name']}.{kind}")
                self.assertEqual(self.container_port(container, probe["grpc"]["port"]), health,
                                 f"{container['name']}.{kind}")

    def test_every_container_has_cpu_and_memory_requests_and_limits(self):
        for container in self.pod["containers"] + self.pod.get("initContainers", []):
            resources = container.get("resources", {})
            for section in ("requests", "limits"):
                for resource in ("cpu", "memory"):
                    self.assertIn(resource, resources.get(section, {}),
                                  f"{container['name']}.resources.{section}.{resource}")

    def test_cpu_request_covers_the_planning_threads(self):
        workers = int(flag_value(self.args, "--workers"))
        cpu = str(self.server["resources"]["requests"]["cpu"])
        cores = float(cpu[:-1]) / 1000 if cpu.endswith("m") else float(cpu)
        self.assertGreaterEqual(cores, workers)

    def test_secrets_the_deployment_mounts_are_the_files_the_server_flags_read(self):
        volumes = {v["name"]: v for v in self.pod["volumes"]}
        mounts = {m["mountPath"].rstrip("/"): m["name"] for m in self.server["volumeMounts"]}
        used = set()
        for flag in SECRET_FLAGS:
            value = flag_value(self.args, flag)
            if value is None:
                continue
            directory, key = os.path.split(value)
            self.assertIn(directory, mounts, f"{flag} {value}: not under a mounted volume")
            volume = volumes[mounts[directory]]
            self.assertIn("secret", volume, f"{flag} {value}: volume {volume['name']} is no Secret")
            name = volume["secret"]["secretName"]
            self.assertIn(name, self.secrets, f"{flag}: Secret {name} not in examples/secrets.yaml")
            secret = self.secrets[name]
            keys = set(secret.get("stringData", {})) | set(secret.get("data", {}))
            self.assertIn(key, keys, f"{flag} {value}: Secret {name} has no key {key}")
            used.add(name)
        mounted = {v["secret"]["secretName"] for v in volumes.values() if "secret" in v}
        self.assertEqual(mounted, used, "a Secret is mounted that no server flag reads")
        # Tokens need TLS (the server refuses them on plaintext).
        if flag_value(self.args, "--tokens"):
            self.assertIsNotNone(flag_value(self.args, "--tls-cert"))
            self.assertIsNotNone(flag_value(self.args, "--tls-key"))

    def test_server_args_use_only_flags_the_server_has(self):
        text = help_of("gkplan-server")
        if text is None:
            self.skipTest("gkplan-server not built")
        for flag in flags_in(self.args):
            self.assertIn(flag, text)

    def test_grace_period_outlasts_the_shutdown_delay_and_the_drain(self):
        delay_ms = int(flag_value(self.args, "--shutdown-delay-ms") or 0)
        drain_ms = int(flag_value(self.args, "--drain-ms") or 30000)
        grace_s = self.pod.get("terminationGracePeriodSeconds", 30)
        self.assertGreater(grace_s * 1000, delay_ms + drain_ms)
        # The readiness probe must notice NOT_SERVING within the delay.
        readiness = self.server["readinessProbe"]
        notice_ms = readiness.get("periodSeconds", 10) * readiness.get("failureThreshold", 3) * 1000
        self.assertLess(notice_ms, delay_ms)

    def test_pods_run_as_the_dockerfile_user_without_privileges(self):
        uid = int(Dockerfile().last("USER").split(":")[0])
        self.assertTrue(self.pod["securityContext"]["runAsNonRoot"])
        self.assertEqual(self.pod["securityContext"]["runAsUser"], uid)
        for container in self.pod["containers"]:
            self.assertFalse(container["securityContext"]["allowPrivilegeEscalation"])

    def test_services_and_the_budget_select_the_deployments_pods(self):
        labels = self.deployment["spec"]["template"]["metadata"]["labels"]
        self.assertEqual(self.deployment["spec"]["selector"]["matchLabels"].items() - labels.items(),
                         set())
        (budget,) = self.of_kind("PodDisruptionBudget")
        self.assertEqual(budget["spec"]["selector"]["matchLabels"].items() - labels.items(), set())
        self.assertLess(budget["spec"]["minAvailable"], self.deployment["spec"]["replicas"])
        services = self.of_kind("Service")
        self.assertEqual(len(services), 2)
        headless = [s for s in services if s["spec"].get("clusterIP") == "None"]
        self.assertEqual(len(headless), 1, "one headless Service for client-side balancing")
        listen = port_of(flag_value(self.args, "--listen"))
        for service in services:
            self.assertEqual(service["spec"]["selector"].items() - labels.items(), set())
            for port in service["spec"]["ports"]:
                self.assertEqual(self.container_port(self.server, port["targetPort"]), listen)


def systemd_unit(name):
    parser = configparser.ConfigParser(strict=False, interpolation=None, delimiters=("=",))
    parser.optionxform = str
    parser.read(path("deploy", "systemd", name), encoding="utf-8")
    return parser


def env_file(name):
    values = {}
    with open(path("deploy", "systemd", name), encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                key, _, value = line.partition("=")
                values[key] = value
    return values


class SystemdTest(unittest.TestCase):
    UNITS = {"gkplan-perception.service": ("gkplan-perception", ("node",)),
             "gkplan-bridge.service": ("gkplan-bridge", ())}

    def exec_start(self, unit):
        text = unit["Service"]["ExecStart"].replace("\\\n", " ").replace("\\", " ")
        return shlex.split(text)

    def test_units_restart_and_read_the_environment_file(self):
        for name in self.UNITS:
            unit = systemd_unit(name)
            self.assertIn(unit["Service"]["Restart"], ("always", "on-failure", "on-abnormal"), name)
            self.assertEqual(unit["Service"]["EnvironmentFile"], "/etc/gkplan/robot.env", name)

    def test_every_variable_the_units_use_is_set_in_robot_env(self):
        env = env_file("robot.env")
        for name in self.UNITS:
            words = self.exec_start(systemd_unit(name))
            for variable in re.findall(r"\$\{(\w+)\}", " ".join(words)):
                self.assertIn(variable, env, f"{name}: ${{{variable}}} not in robot.env")

    def test_dds_configuration_comes_from_cyclonedds_uri(self):
        env = env_file("robot.env")
        self.assertTrue(env["CYCLONEDDS_URI"].startswith("file:///"), env["CYCLONEDDS_URI"])
        self.assertIn("ROS_DOMAIN_ID", env)

    def test_commands_use_only_flags_the_binaries_have(self):
        for name, (binary, subcommand) in self.UNITS.items():
            words = self.exec_start(systemd_unit(name))
            self.assertEqual(os.path.basename(words[0]), binary)
            text = help_of(binary, *subcommand)
            if text is None:
                continue
            for flag in flags_in(words):
                self.assertIn(flag, text, f"{name}: {binary} has no {flag}")


class NginxTest(unittest.TestCase):
    def read(self, name):
        with open(path("deploy", "nginx", name), encoding="utf-8") as f:
            return f.read()

    def test_every_config_proxies_grpc_with_the_shared_retry_settings(self):
        for name in ("gkplan.conf", "gkplan-tls.conf", "local.conf.in"):
            text = self.read(name)
            self.assertRegex(text, r"grpcs?://gkplan_servers;", name)
            self.assertRegex(text, r"include ([^;]*grpc-proxy\.conf|@PROXY_CONF@);", name)
            self.assertRegex(text, r"keepalive \d+;", name)
            self.assertRegex(text, r"listen [^;]*http2;", name)

    def test_the_local_config_includes_the_shared_proxy_settings(self):
        self.assertIn('proxy="$here/grpc-proxy.conf"', self.read("render-local.sh"))

    def test_proxy_retries_on_the_next_upstream_and_accepts_the_servers_largest_request(self):
        text = self.read("grpc-proxy.conf")
        retry = re.search(r"grpc_next_upstream ([^;]*);", text).group(1).split()
        self.assertIn("error", retry)
        self.assertIn("non_idempotent", retry)
        size = re.search(r"client_max_body_size (\d+)([km]?);", text)
        scale = {"": 1, "k": 1 << 10, "m": 1 << 20}[size.group(2)]
        server_default = 4 << 20  # --max-message-bytes
        self.assertGreaterEqual(int(size.group(1)) * scale, server_default)


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin-dir", default="", help="where the built binaries are (for --help)")
    known, rest = parser.parse_known_args()
    BIN_DIR = known.bin_dir
    unittest.main(argv=[sys.argv[0]] + rest)
