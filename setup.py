from glob import glob

from setuptools import find_packages, setup

package_name = 'usv_planner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=['usv_planner*', 'usv_sim*', 'usv_interfaces_py*',
                                   'usv_tools*']),
    package_data={'usv_planner': ['py.typed'], 'usv_sim': ['py.typed'],
                  'usv_interfaces_py': ['py.typed'], 'usv_tools': ['py.typed']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='usv_planner developers',
    description='ACO/ACOLS/PSO path planning for USVs, with a CyberShip II simulator',
    license='Apache-2.0',
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'usv_bench = usv_tools.bench:main',
            'planner_node = usv_planner.node:main',
            'simulator_node = usv_sim.node:main',
            'usv_replay = usv_tools.replay:main',
            'usv_demo = usv_tools.demo:main',
            'usv_bag_recover = usv_tools.bag_recover:main',
            'usv_live = usv_tools.live:main',
        ],
    },
)
