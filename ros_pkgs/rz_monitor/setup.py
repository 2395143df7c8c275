from setuptools import setup

package_name = "rz_monitor"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="rz maintainers",
    maintainer_email="maintainers@rz.invalid",
    description="The monitor node and the vehicle load-balance check",
    license="Apache-2.0",
    entry_points={"console_scripts": ["monitor = rz_monitor.monitor_node:main",
                                    "load_balance = rz_monitor.load_balance_node:main",
                                    "vehicle_monitor = rz_monitor.vehicle_monitor_node:main"]},
)
